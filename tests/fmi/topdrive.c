/* TopDriveC: a rig top drive with a speed controller, as an FMI 2.0 co-simulation FMU in C.
 * The same discrete equations as the project's Python TopDrive; the tests compare the two,
 * and compare this one with a Python re-implementation of the equations.
 *
 * State per internal step: rotor speed W (output Omega_0), controller integral I and the
 * filtered surface torque Tf (used by "ztorque" only).  Inputs T_0 [N m] (the pipe's
 * surface torque) and Omega_set [rad/s] are held over a communication step.  One internal
 * step of length dt:
 *   Wc    = Omega_set                      (stiff, softtorque)
 *         = Omega_set - (T_0 - Tf) / Z     (ztorque)
 *   den   = J_td + dt kp + dt^2 ki         backward Euler of J dW/dt = Tm - T_0,
 *   W'    = (J_td W + dt (kp Wc + ki I + dt ki Wc - T_0)) / den,  Tm = kp (Wc - W) + ki I,
 *   I'    = I + dt (Wc - W')               dI/dt = Wc - W
 *   Tm    = kp (Wc - W') + ki I'
 *   |Tm| > T_max: Tm = copysign(T_max, Tm), W' = W + dt (Tm - T_0) / J_td, I' = I
 *                 (clamping anti-windup; the step counts as saturated)
 *   Tf'   = Tf + (dt / tau_f) (T_0 - Tf)
 * The expressions are written in this order so that, compiled without -ffast-math and
 * without FMA contraction, every operation rounds as the same expression does in Python.
 *
 * A communication step h takes k steps of dt if h = k dt (to 1e-9 relative), else
 * m = ceil(h / dt) equal sub-steps h / m; h below 1e-6 dt (or not finite) is refused.
 * Calls in a state where FMI 2.0 (sec. 4.2.4) does not allow them answer fmi2Error with a
 * log message, and the instance enters the error state (then only fmi2Get*, fmi2Reset and
 * fmi2FreeInstance are accepted).  A non-finite input makes doStep answer fmi2Discard with
 * the state unchanged. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* Value references; the model description (tests/fmi/topdrive_c.py) uses the same. */
enum { J_TD, KP, KI, T_MAX, Z, TAU_F, DT, OMEGA_INIT, T0_INIT, T_0, OMEGA_SET, OMEGA_0, T_M,
       N_REAL, SATURATED = N_REAL, CONTROLLER };
enum { STIFF, SOFTTORQUE, ZTORQUE };
static const char *CONTROLLERS[] = {"stiff", "softtorque", "ztorque"};
static const char *REAL_NAMES[] = {"J_td", "kp", "ki", "T_max", "Z", "tau_f", "dt", "Omega_init",
                                   "T0_init", "T_0", "Omega_set", "Omega_0", "T_m"};
/* Test values, not a particular rig: the defaults of the model description. */
static const double DEFAULTS[N_REAL] = {2000.0, 1e5, 1e6, 1e5, 400.0, 1.0, 1e-3,
                                        6.283185307179586, 0.0, 0.0, 6.283185307179586,
                                        6.283185307179586, 0.0};

typedef enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR } State;
static const char *STATE_NAMES[] = {"instantiated", "initialization mode", "step complete",
                                    "step failed", "terminated", "error"};
#define IN(...) in_states(c, (const State[]){__VA_ARGS__}, \
                          sizeof((const State[]){__VA_ARGS__}) / sizeof(State))

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    State state;
    double r[N_REAL];      /* parameters, inputs and outputs by value reference */
    int controller, saturated;
    double W, I, Tf;       /* the state between internal steps */
    double time;           /* end of the last accepted step */
} TopDrive;

static void say(TopDrive *c, fmi2Status s, const char *fmt, ...) {
    char text[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, s, "logStatusError", text);
}

/* Refuse the call: log why, enter the error state, answer fmi2Error. */
#define REFUSE(...) (say(c, fmi2Error, __VA_ARGS__), c->state = ERROR, fmi2Error)

static int in_states(TopDrive *c, const State *allowed, size_t n) {
    for (size_t i = 0; i < n; i++) if (c->state == allowed[i]) return 1;
    return 0;
}

static fmi2Status wrong_state(TopDrive *c, const char *call) {
    return REFUSE("%s is not allowed in state %s", call, STATE_NAMES[c->state]);
}

static void defaults(TopDrive *c) {
    memcpy(c->r, DEFAULTS, sizeof DEFAULTS);
    c->controller = STIFF;
    c->saturated = 0;
    c->time = 0.0;
    c->state = INSTANTIATED;
}

/* The initial state from the parameters (exitInitializationMode; outputs read before). */
static void initial_state(TopDrive *c) {
    double *r = c->r;
    c->W = r[OMEGA_INIT];
    c->I = r[KI] > 0.0 ? r[T0_INIT] / r[KI] : 0.0;
    c->Tf = r[T0_INIT];
    r[OMEGA_0] = c->W;
    r[T_M] = r[T0_INIT];   /* the torque that holds the initial steady speed */
    c->saturated = 0;
}

/* One internal step of length dt (the equations of the file's header, in their order). */
static void step(TopDrive *c, double dt) {
    const double *r = c->r;
    double J = r[J_TD], kp = r[KP], ki = r[KI], T0 = r[T_0];
    double W = c->W, I = c->I, Wc = r[OMEGA_SET];
    if (c->controller == ZTORQUE) Wc = r[OMEGA_SET] - (T0 - c->Tf) / r[Z];
    double den = J + dt * kp + dt * dt * ki;
    double W_new = (J * W + dt * (kp * Wc + ki * I + dt * ki * Wc - T0)) / den;
    double I_new = I + dt * (Wc - W_new);
    double Tm = kp * (Wc - W_new) + ki * I_new;
    if (fabs(Tm) > r[T_MAX]) {
        Tm = copysign(r[T_MAX], Tm);
        W_new = W + dt * (Tm - T0) / J;
        I_new = I;
        c->saturated = 1;
    }
    c->Tf = c->Tf + (dt / r[TAU_F]) * (T0 - c->Tf);
    c->W = W_new;
    c->I = I_new;
    c->r[T_M] = Tm;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    (void)guid; (void)resources; (void)visible; (void)logging;
    if (!cb || type != fmi2CoSimulation) return NULL;
    TopDrive *c = calloc(1, sizeof(TopDrive));
    if (!c) return NULL;
    c->cb = *cb;
    strncpy(c->name, name ? name : "", sizeof(c->name) - 1);
    defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;   /* errors are always logged; there is nothing else to log */
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    TopDrive *c = comp;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    if (!IN(INSTANTIATED)) return wrong_state(c, "fmi2SetupExperiment");
    if (!isfinite(start)) return REFUSE("fmi2SetupExperiment: startTime = %g is not finite", start);
    c->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    TopDrive *c = comp;
    if (!IN(INSTANTIATED)) return wrong_state(c, "fmi2EnterInitializationMode");
    c->state = INITIALIZATION;
    initial_state(c);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    TopDrive *c = comp;
    const double *r = c->r;
    if (!IN(INITIALIZATION)) return wrong_state(c, "fmi2ExitInitializationMode");
    for (int i = 0; i <= OMEGA_SET; i++)
        if (!isfinite(r[i])) return REFUSE("%s = %g is not finite", REAL_NAMES[i], r[i]);
    for (int i = J_TD; i <= DT; i++)
        if (i != KP && i != KI && !(r[i] > 0.0))
            return REFUSE("%s = %g is outside the allowed range (0, inf)", REAL_NAMES[i], r[i]);
    if (r[KP] < 0.0 || r[KI] < 0.0)
        return REFUSE("kp = %g, ki = %g: the gains must be >= 0", r[KP], r[KI]);
    initial_state(c);
    c->state = STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_set_state) {
    TopDrive *c = comp;
    const double dt = c->r[DT];
    (void)no_set_state;
    if (!IN(STEP_COMPLETE)) return wrong_state(c, "fmi2DoStep");
    if (!(h >= 1e-6 * dt && isfinite(h)))
        return REFUSE("fmi2DoStep from t = %.17g s: communicationStepSize = %.17g s is outside "
                      "the allowed range [%.17g, inf) s (1e-6 of dt = %.17g s and up)",
                      t, h, 1e-6 * dt, dt);
    /* the communication point is the FMU's time up to 1e-2 of the step plus 8 ulp */
    if (!(fabs(t - c->time) <= 1e-2 * h + 8 * 2.220446049250313e-16 * fabs(c->time)))
        return REFUSE("fmi2DoStep: currentCommunicationPoint = %.17g s differs from the FMU's "
                      "time %.17g s", t, c->time);
    if (!isfinite(c->r[T_0]) || !isfinite(c->r[OMEGA_SET])) {
        say(c, fmi2Warning, "fmi2DoStep from t = %.17g s: input T_0 = %g or Omega_set = %g is "
            "not finite; the state is unchanged", t, c->r[T_0], c->r[OMEGA_SET]);
        c->state = STEP_FAILED;
        return fmi2Discard;
    }
    /* the split of fmus/common/substeps.py: k steps of dt if h = k dt, else ceil(h/dt) */
    double m = nearbyint(h / dt), sub = dt;   /* nearbyint: ties to even, as Python's round */
    if (!(m >= 1.0 && fabs(m * dt - h) <= 1e-9 * h)) {
        m = ceil(h / dt);
        sub = h / m;
    }
    c->saturated = 0;
    for (double i = 0; i < m; i++) step(c, sub);
    c->r[OMEGA_0] = c->W;
    c->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    TopDrive *c = comp;
    if (!IN(STEP_COMPLETE, STEP_FAILED)) return wrong_state(c, "fmi2Terminate");
    c->state = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    defaults(comp);
    return fmi2OK;
}

#define GETTABLE IN(INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR)

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    TopDrive *c = comp;
    if (!GETTABLE) return wrong_state(c, "fmi2GetReal");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return REFUSE("fmi2GetReal: %u is no Real", vr[i]);
        v[i] = c->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[]) {
    TopDrive *c = comp;
    if (!GETTABLE) return wrong_state(c, "fmi2GetInteger");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != SATURATED) return REFUSE("fmi2GetInteger: %u is no Integer", vr[i]);
        v[i] = c->saturated;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String v[]) {
    TopDrive *c = comp;
    if (!GETTABLE) return wrong_state(c, "fmi2GetString");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != CONTROLLER) return REFUSE("fmi2GetString: %u is no String", vr[i]);
        v[i] = CONTROLLERS[c->controller];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean v[]) {
    TopDrive *c = comp;
    (void)vr; (void)v;
    if (!GETTABLE) return wrong_state(c, "fmi2GetBoolean");
    return n ? REFUSE("fmi2GetBoolean: the FMU has no Boolean") : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    TopDrive *c = comp;
    if (!IN(INSTANTIATED, INITIALIZATION, STEP_COMPLETE)) return wrong_state(c, "fmi2SetReal");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= OMEGA_0) return REFUSE("fmi2SetReal: %u is no settable Real", vr[i]);
        if (vr[i] < T_0 && c->state == STEP_COMPLETE)
            return REFUSE("fmi2SetReal: parameter %s is fixed after initialization",
                          REAL_NAMES[vr[i]]);
    }
    for (size_t i = 0; i < n; i++) c->r[vr[i]] = v[i];
    if (c->state == INITIALIZATION) initial_state(c);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String v[]) {
    TopDrive *c = comp;
    if (!IN(INSTANTIATED, INITIALIZATION))
        return c->state == STEP_COMPLETE
            ? REFUSE("fmi2SetString: parameter controller is fixed after initialization")
            : wrong_state(c, "fmi2SetString");
    for (size_t i = 0; i < n; i++) {
        int found = -1;
        if (vr[i] != CONTROLLER) return REFUSE("fmi2SetString: %u is no String", vr[i]);
        for (int k = 0; k < 3; k++) if (v[i] && strcmp(v[i], CONTROLLERS[k]) == 0) found = k;
        if (found < 0)
            return REFUSE("controller = '%s' is not allowed; choose stiff, softtorque or ztorque",
                          v[i] ? v[i] : "(null)");
        c->controller = found;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[]) {
    TopDrive *c = comp;
    (void)vr; (void)v;
    if (!IN(INSTANTIATED, INITIALIZATION, STEP_COMPLETE)) return wrong_state(c, "fmi2SetInteger");
    return n ? REFUSE("fmi2SetInteger: saturated is an output") : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean v[]) {
    TopDrive *c = comp;
    (void)vr; (void)v;
    if (!IN(INSTANTIATED, INITIALIZATION, STEP_COMPLETE)) return wrong_state(c, "fmi2SetBoolean");
    return n ? REFUSE("fmi2SetBoolean: the FMU has no Boolean") : fmi2OK;
}

/* Not supported (capability flags false in the model description): refused. */
#define UNSUPPORTED(call) { TopDrive *c = comp; return REFUSE("%s is not supported", call); }
fmi2Status fmi2CancelStep(fmi2Component comp) UNSUPPORTED("fmi2CancelStep")
fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetStatus") }
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetRealStatus") }
fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetIntegerStatus") }
fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetBooleanStatus") }
fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetStringStatus") }
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    (void)s; UNSUPPORTED("fmi2GetFMUstate") }
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate s) {
    (void)s; UNSUPPORTED("fmi2SetFMUstate") }
fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    (void)s; UNSUPPORTED("fmi2FreeFMUstate") }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; UNSUPPORTED("fmi2SerializedFMUstateSize") }
fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; UNSUPPORTED("fmi2SerializeFMUstate") }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) {
    (void)b; (void)n; (void)s; UNSUPPORTED("fmi2DeSerializeFMUstate") }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    UNSUPPORTED("fmi2GetDirectionalDerivative") }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)order; (void)v; UNSUPPORTED("fmi2SetRealInputDerivatives") }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)vr; (void)n; (void)order; (void)v; UNSUPPORTED("fmi2GetRealOutputDerivatives") }
