"""Stepper of the drill-pipe wave PDEs: holds the invariants, calls kernels.pipe_step."""
from __future__ import annotations

import math

import numpy as np

from . import kernels
from .deviation import deviation_records, newton_thresholds, steady_profile
from .grid import PipeGrid, pipe_grid
from .params import DrillPipeParams
from ..common.state import StateFields


class NonFiniteStateError(FloatingPointError):
    """A drill-pipe input or state became NaN or infinite; the message names which and when."""


class PipeStepper:
    """Drill pipe of chapter 5 on a :class:`PipeGrid`, advanced by :func:`kernels.pipe_step`.

    The invariants alpha_a, beta_a (N_a + 1 nodes) and alpha_t, beta_t (N_t + 1 nodes) are
    allocated once.  Time is t = t0 + n dt from the step counter n (restarted from the
    current time when the step length changes, :meth:`advance`).  The latest outputs
    W_L, T_L (to the BHA), T_0, V_0 (to the rig) and the incoming invariants at x = L are
    the vector ``y`` (:func:`kernels.write_outputs`; also properties), valid from
    construction on.
    The constructor starts at rest; use :meth:`from_steady_state` or :meth:`from_state`.
    """

    component = "drillpipe"
    inputs = ("V_L", "Omega_L", "H_0", "Omega_0")   # u of :meth:`advance`
    outputs = ("W_L", "T_L", "T_0", "V_0", "alpha_a_L", "alpha_t_L")   # y

    def __init__(self, params: DrillPipeParams, grid: PipeGrid | None = None, t0: float = 0.0):
        self.params = params
        self.grid = grid if grid is not None else pipe_grid(params)
        self.t0 = float(t0)
        self.n = 0
        self.alpha_a = np.zeros(self.grid.N_a + 1)
        self.beta_a = np.zeros(self.grid.N_a + 1)
        self.alpha_t = np.zeros(self.grid.N_t + 1)
        self.beta_t = np.zeros(self.grid.N_t + 1)
        g = self.grid
        m_ratio = params.J / (params.A * params.r_po ** 2)
        self._constants = np.array([g.C_a, g.C_t, g.dt, params.k_a, params.k_t, params.Z_a,
                                    params.Z_t, params.mu_s / (params.rho * params.A),
                                    m_ratio, params.r_po, *newton_thresholds(m_ratio)])
        self.dev_a, self.dev_t = deviation_records(params, self.grid)
        self._short = self._constants.copy()   # the constants of a shorter step (constants())
        self._dt = g.dt   # length of the steps counted by n
        self.y = np.empty(6)
        self._u = np.empty(4)
        self._read_outputs()

    @classmethod
    def from_steady_state(cls, params: DrillPipeParams, V_0: float, H_0: float, Omega_0: float,
                          T_0: float, grid: PipeGrid | None = None, t0: float = 0.0) -> PipeStepper:
        """Steady state of Appendix C.1 (uniform V_0, Omega_0; W(0) = -H_0, T(0) = T_0).

        It is a fixed point of the scheme when stepped with V_L = V_0, Omega_L = Omega_0.
        Given the interface torque T_L0 instead, T_0 = T_L0 + k_t rho J Omega_0 L.  With a
        survey, W and T are the steady torque-and-drag profile from the same top values
        (:func:`deviation.steady_profile`), near the scheme's fixed point (O(dx)).
        """
        s = cls(params, grid, t0)
        p, g = s.params, s.grid
        if s.dev_a.shape[0] == 0:
            kernels.steady_state(s.alpha_a, s.beta_a, s.alpha_t, s.beta_t,
                                 (V_0, H_0, Omega_0, T_0), (p.k_a, p.Z_a, p.c_a, g.dx_a),
                                 (p.k_t, p.Z_t, p.c_t, g.dx_t))
        else:
            W, T = steady_profile(p, g, s.dev_a, s.dev_t, V_0, Omega_0, -H_0, T_0, True)
            kernels.to_invariants(np.full(g.N_a + 1, float(V_0)), W, p.Z_a, s.alpha_a, s.beta_a)
            kernels.to_invariants(np.full(g.N_t + 1, float(Omega_0)), T, p.Z_t, s.alpha_t,
                                  s.beta_t)
        s._read_outputs()
        return s

    @classmethod
    def from_state(cls, params: DrillPipeParams, V, W, Omega, T, grid: PipeGrid | None = None,
                   t0: float = 0.0) -> PipeStepper:
        """State from nodal V, W (N_a + 1 values) and Omega, T (N_t + 1 values) at t0.

        The boundary nodes are taken as given: they should satisfy (5.5), (5.6) with the
        inputs at t0.
        """
        s = cls(params, grid, t0)
        arrays = {"V": (V, s.grid.N_a), "W": (W, s.grid.N_a),
                  "Omega": (Omega, s.grid.N_t), "T": (T, s.grid.N_t)}
        for name, (a, N) in arrays.items():
            if np.shape(a) != (N + 1,):
                raise ValueError(f"{name} has shape {np.shape(a)}, the grid needs ({N + 1},)")
        kernels.to_invariants(np.asarray(V, float), np.asarray(W, float), s.params.Z_a,
                              s.alpha_a, s.beta_a)
        kernels.to_invariants(np.asarray(Omega, float), np.asarray(T, float), s.params.Z_t,
                              s.alpha_t, s.beta_t)
        s._check_state()
        s._read_outputs()
        return s

    @property
    def t(self) -> float:
        """Time of the current level, t0 + n dt [s]."""
        return self.t0 + self.n * self._dt

    def step(self, V_L: float, Omega_L: float, H_0: float, Omega_0: float):
        """Advance one dt with the interface velocities and rig inputs at the new time.

        Returns (W_L, T_L, T_0, V_0) at the new time; raises NonFiniteStateError naming the
        input or state that is not finite.
        """
        self._u[:] = V_L, Omega_L, H_0, Omega_0
        self.advance(self._u, 1)
        return self.W_L, self.T_L, self.T_0, self.V_0

    def constants(self, dt: float) -> np.ndarray:
        """The constants (:data:`kernels.CONSTANTS`) of :func:`kernels.pipe_steps`
        for steps of length dt <= grid.dt: the grid's for dt = grid.dt, else with the
        Courant numbers C_i dt / grid.dt (5.35 on the same grid), written in place when dt
        changes (a master repeating its macro step allocates nothing)."""
        if dt == self.grid.dt:
            return self._constants
        c = self._short
        if c[2] != dt:
            if not 0.0 < dt < self.grid.dt:   # a longer step has a Courant number above 1
                raise ValueError(f"{self.component}: step dt = {dt!r} s is outside the allowed "
                                 f"range (0, {self.grid.dt!r}] s of the grid")
            scale = dt / self.grid.dt
            c[0], c[1], c[2] = self.grid.C_a * scale, self.grid.C_t * scale, dt
        return c

    def advance(self, u: np.ndarray, m: int, dt: float | None = None) -> None:
        """m steps of length dt (default grid.dt; at most grid.dt, :meth:`constants`) with
        the inputs u = (V_L, Omega_L, H_0, Omega_0) held (:func:`kernels.pipe_steps`);
        raises NonFiniteStateError as :meth:`step`."""
        dt = self.grid.dt if dt is None else dt
        c = self.constants(dt)
        if dt != self._dt:
            self.t0, self.n, self._dt = self.t, 0, dt
        done = kernels.pipe_steps(m, self.alpha_a, self.beta_a, self.alpha_t, self.beta_t, u, c,
                                  self.dev_a, self.dev_t, self.y)
        if done == m:
            self.n += m
            return
        if done < 0:
            bad = ", ".join(f"{k} = {v!r}" for k, v in zip(self.inputs, u.tolist())
                            if not math.isfinite(v))
            raise NonFiniteStateError(f"{self.component}: input {bad} at "
                                      f"t = {self.t + dt:.9g} s (step {self.n + 1})")
        self.n += done + 1
        self._check_state()
        out = tuple(self.y[:4].tolist())
        raise NonFiniteStateError(f"{self.component}: outputs (W_L, T_L, T_0, V_0) = {out} "
                                  f"at t = {self.t:.9g} s (step {self.n})")

    @property
    def W_L(self) -> float:
        """Axial force of the pipe on the BHA (5.43a) [N]."""
        return self.y.item(0)

    @property
    def T_L(self) -> float:
        """Torque of the pipe on the BHA (5.43b) [N m]."""
        return self.y.item(1)

    @property
    def T_0(self) -> float:
        """Surface torque T(t, 0) [N m]."""
        return self.y.item(2)

    @property
    def V_0(self) -> float:
        """Hook speed V(t, 0) [m/s]."""
        return self.y.item(3)

    def _read_outputs(self):
        kernels.write_outputs(self.alpha_a, self.beta_a, self.alpha_t, self.beta_t,
                              self.params.Z_a, self.params.Z_t, self.y)

    def _check_state(self):
        """Raise NonFiniteStateError naming the first non-finite invariant, node and time.

        Called when an output is not finite (and on :meth:`from_state`): with finite inputs
        a non-finite node reaches a boundary output within N steps, since the scheme moves
        values one node per step and the source couples alpha and beta at each node.
        """
        g = self.grid
        families = (("alpha_a", self.alpha_a, g.dx_a), ("beta_a", self.beta_a, g.dx_a),
                    ("alpha_t", self.alpha_t, g.dx_t), ("beta_t", self.beta_t, g.dx_t))
        for name, a, dx in families:
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                p = int(bad[0])
                raise NonFiniteStateError(
                    f"{self.component}: state {name}[{p}] = {float(a[p])!r} (x = {p * dx:.6g} m)"
                    f" at t = {self.t:.9g} s (step {self.n}); {bad.size} non-finite node(s)")

    # --- state getters (5.26), (5.27) -----------------------------------------------

    def _family_state(self, alpha, beta, Z):
        v, f = np.empty_like(alpha), np.empty_like(alpha)
        kernels.from_invariants(alpha, beta, Z, v, f)
        return v, f

    @property
    def x_a(self) -> np.ndarray:
        """Axial nodes [m]."""
        return self.grid.x_a

    @property
    def x_t(self) -> np.ndarray:
        """Torsional nodes [m]."""
        return self.grid.x_t

    def V(self) -> np.ndarray:
        """Axial velocity V(t, x_p) [m/s], downward positive."""
        return self._family_state(self.alpha_a, self.beta_a, self.params.Z_a)[0]

    def W(self) -> np.ndarray:
        """Axial force W(t, x_p) [N], positive in compression."""
        return self._family_state(self.alpha_a, self.beta_a, self.params.Z_a)[1]

    def Omega(self) -> np.ndarray:
        """Angular velocity Omega(t, x_p) [rad/s]."""
        return self._family_state(self.alpha_t, self.beta_t, self.params.Z_t)[0]

    def T(self) -> np.ndarray:
        """Torque T(t, x_p) [N m]."""
        return self._family_state(self.alpha_t, self.beta_t, self.params.Z_t)[1]

    # --- energy balance: dE/dt = power_top - power_bottom - dissipation ----------------

    def stored_energy(self) -> float:
        """Kinetic + strain energy, integral of rho A V^2/2 + W^2/(2 A E) + rho J Omega^2/2
        + T^2/(2 J G) dx (trapezoidal rule on the nodes) [J]."""
        p, g = self.params, self.grid
        return (kernels.family_energy(self.alpha_a, self.beta_a, p.Z_a, p.c_a, g.dx_a)
                + kernels.family_energy(self.alpha_t, self.beta_t, p.Z_t, p.c_t, g.dx_t))

    def dissipation(self) -> float:
        """Power dissipated by the distributed damping, integral of k_a rho A V^2
        + k_t rho J Omega^2 dx [W]."""
        p, g = self.params, self.grid
        D_a = kernels.family_dissipation(self.alpha_a, self.beta_a, p.k_a, p.Z_a, p.c_a, g.dx_a)
        D_t = kernels.family_dissipation(self.alpha_t, self.beta_t, p.k_t, p.Z_t, p.c_t, g.dx_t)
        return D_a + D_t

    def power_top(self) -> float:
        """Power the rig puts into the pipe at x = 0: W(0) V(0) + T(0) Omega(0) [W]
        (= -H_0 V_0 + T_0 Omega_0)."""
        p = self.params
        return (kernels.force(self.alpha_a[0], self.beta_a[0], p.Z_a) * self.V_0
                + self.T_0 * kernels.velocity(self.alpha_t[0], self.beta_t[0]))

    def power_bottom(self) -> float:
        """Power the pipe delivers to the BHA at x = L: W_L V_L + T_L Omega_L [W]."""
        return (self.W_L * kernels.velocity(self.alpha_a[-1], self.beta_a[-1])
                + self.T_L * kernels.velocity(self.alpha_t[-1], self.beta_t[-1]))

    def state_fields(self) -> StateFields:
        """What a saved state holds besides ``y``: the invariants (5.26-5.27) and the time
        counter t0 + n dt of the current step length (``_u`` is work space of :meth:`step`)."""
        return StateFields(arrays={"alpha_a": self.alpha_a, "beta_a": self.beta_a,
                                   "alpha_t": self.alpha_t, "beta_t": self.beta_t},
                           attributes={"t0": (self, "t0"), "n": (self, "n"), "dt": (self, "_dt")})
