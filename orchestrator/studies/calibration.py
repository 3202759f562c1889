"""Calibration of what chapter 5 does not print, scored against the chapter's statements.

Each candidate is a set of values for the free dimensions (:data:`FREE`); for each one the
three chapter-5 studies (ch5_operating, ch5_tuning, ch5_robustness, or reduced versions)
run on Dask into their own stores under ``ROOT/<candidate>/``, and the candidate is scored
against every statement of :mod:`drillcosim.analysis.ch5_statements`.  Coarse to fine:
the coarse stage is a fixed design (:func:`coarse_candidates`); the fine stage varies
each numeric dimension of the best coarse candidate at Courant 1 one at a time
(:func:`refine`): below Courant 1 the upwind scheme's numerical diffusion smooths the cut
surface and damps the regenerative effect (Sec. 5.2.2), so a coarse-grid optimum would be
refined in a numerical artefact.
Every candidate with a Courant number below 1 has its grid-converged twin (the same
physics at Courant ~1) in the design, so a result that only numerical diffusion gives is
reported beside the one without it.

Size (budget: under 45 min on two cores shared with other jobs, 56-122 s per candidate
measured at load 6-14): 17 coarse candidates (the cost of 18: one runs twice as long) and
at most 9 fine ones, 348 runs per candidate (60 operating, 144 tuning, 144 robustness), so
at most 26 candidates, 9 048 runs (the cost of 27).  Measured: 38 min (2 305 s) for
the 26, under `nice -n 5` at load 11.3 at the start and 8.5 at the end (1-min averages;
other jobs on the machine), the coarse stage 27 min.

``ROOT/ranking.csv`` (holds / fails / not measurable per candidate), ``ROOT/scores.csv``
(the verdict of every statement per candidate) and ``ROOT/calibration.md`` are written
at the end; all runs stay in the stores.
"""
from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from drillcosim.studies.builtin import builtin_data
from drillcosim.studies.spec import parse_spec

FREE = {
    "pipe.k_a": "axial distributed damping of (5.2b): chapter 5 prints no value (Table B.3 has none)",
    "pipe.k_t": "torsional distributed damping of (5.4b): not printed either, and nothing ties "
                "it to k_a",
    "rock.mu": "wear-flat friction coefficient of (5.8b): chapter 5 prints eps = sigma only",
    "bitrock.bit.b": "bit height: chapter 5 prints no bit height (22.2 cm in Table 3.1, 22.2 mm "
                     "as read in chapter 4)",
    "bitrock.bit.profile": "bit profile: Sec. 5.2.2.1 says parabolic, but the lumped chapters "
                           "use profile-free laws; linear is the other profile of Sec. 3.5.2.1",
    "courant": "Courant number of the cut-surface transport (cells n_theta): Algorithm 5.1 "
               "gives the upwind scheme (5.44), not the grid, and the numerical diffusion "
               "of a coarse grid damps the regenerative effect",
    "t_end": "run length: the thesis plots steady-state windows without saying how long it ran",
    "t_start": "start of the averaging window of (5.47)-(5.49): not printed",
    "dV_b": "initial perturbation: the runs start from the steady state of Appendix C.1 "
            "(Sec. 5.3) plus an axial velocity dV_b [m/s] on the BHA "
            "(solvers.chapter5.initial_model); chapter 5 prints no perturbation (chapter 2 "
            "starts from displacements of 1e-4, Sec. 2.3).  The limit cycle of an unstable "
            "steady state should not depend on it, a bistable point's may",
}

DEFAULTS = {"courant": 1.0, "pipe.k_a": 0.5, "pipe.k_t": 0.5, "rock.mu": 1.0,
            "bitrock.bit.b": 0.0222, "bitrock.bit.profile": "parabolic",
            "t_end": 80.0, "t_start": 40.0, "dV_b": 1e-4}
"""Today's chapter-5 values (presets.chapter5, RUN_DEFAULTS, the dV_b of
solvers.chapter5.initial_model): the coarse design's centre."""

GRIDS = {"operating": "ch5_operating", "tuning": "ch5_tuning", "robustness": "ch5_robustness"}

REDUCED = {
    "operating": {"product": {"rock": [120e6, 60e6], "model": ["BM", "AST"],
                              "H_0": [16.9e3, 56.6e3], "rpm": [60.0, 120.0]}},
    "tuning": {"product": {"L": [1000.0], "rock": [60e6], "bha.K_b": [1522.5e3, 1979.2e3],
                           "bha.beta_deg": [30.0, 45.0]}},
    "robustness": {"product": {"rpm": [60.0], "H_0": [56.6e3], "L": [1000.0],
                               "rock": [60e6, 120e6]}},
}
"""Reduced grids (chosen: a few points of each study, for the test of the ranking)."""


def name(values: dict) -> str:
    """A candidate's folder name: its values that differ from DEFAULTS (or "defaults")."""
    short = {"courant": "C", "pipe.k_a": "ka", "pipe.k_t": "kt", "rock.mu": "mu",
             "bitrock.bit.b": "b", "bitrock.bit.profile": "", "t_end": "T", "t_start": "T0", "dV_b": "dV"}
    parts = [f"{short[k]}{v:g}" if isinstance(v, float) else f"{v}"
             for k, v in values.items() if values[k] != DEFAULTS[k]]
    return "_".join(parts) or "defaults"


def candidate(**changes) -> dict:
    """DEFAULTS with ``changes`` (keyword names: courant, k_a, k_t, mu, b, profile, t_end,
    t_start, dV_b), checked against FREE."""
    keys = {"courant": "courant", "k_a": "pipe.k_a", "k_t": "pipe.k_t", "mu": "rock.mu",
            "b": "bitrock.bit.b", "profile": "bitrock.bit.profile", "t_end": "t_end",
            "t_start": "t_start", "dV_b": "dV_b"}
    from drillcosim.fmus.common.validation import check_choice
    out = dict(DEFAULTS)
    for k, v in changes.items():
        out[keys[check_choice("calibration dimension", k, tuple(keys))]] = v
    return out


def coarse_candidates() -> list[dict]:
    """The coarse design (17 candidates, the cost of 18: one runs twice as long).

    k_a = k_t in {0.2, 0.5, 1.0} 1/s crossed with mu in {0.6, 1.0} (the range of the first
    scan) at Courant 1 (n_theta = 166 at 60 rpm), and (k, mu) = (0.2, 0.6), (0.5, 1.0),
    (1.0, 0.6), (1.0, 1.0) at Courant 0.06 (n_theta = 10); one at a time from the defaults
    at Courant 1: k_a = 2 1/s, the bit height 222 mm (Table 3.1's 22.2 cm), the linear
    profile, a doubled run length and the initial perturbation dV_b = 1e-3, 1e-2 and
    -1e-3 m/s.

    Left out of the earlier 42-candidate design (50 min) to fit the time budget, as
    dominated in its ranking: Courant 0.24 and 0.12 (neither the most statements, which
    came at 0.06, nor the grid-converged answer, at 1; the fine stage varies the Courant
    number x0.7), (k, mu) = (0.2, 1.0) and (0.5, 0.6) at Courant 0.06 (their Courant-1
    twins held no statement in a first, aborted run of this design's predecessor on
    this code; (0.2, 0.6) is kept, the most statements in the 42-candidate run), the
    k_a != k_t pairs other than k_a = 2 (the best at Courant 1) and the
    bit heights 11.1 and 44.4 mm (the fine stage varies b x0.7 and x1.4).
    """
    out = [candidate(k_a=k, k_t=k, mu=mu) for k in (0.2, 0.5, 1.0) for mu in (0.6, 1.0)]
    out += [candidate(courant=0.06, k_a=k, k_t=k, mu=mu)
            for k, mu in ((0.2, 0.6), (0.5, 1.0), (1.0, 0.6), (1.0, 1.0))]
    out += [candidate(k_a=2.0), candidate(b=0.222), candidate(profile="linear"),
            candidate(t_end=160.0, t_start=80.0)]
    return out + [candidate(dV_b=d) for d in (1e-3, 1e-2, -1e-3)]


def refine(best: dict, dims=("pipe.k_a", "pipe.k_t", "rock.mu", "bitrock.bit.b", "courant")) -> list[dict]:
    """The fine stage: each of ``dims`` of ``best`` times 0.7 and 1.4 (Courant capped at 1,
    t_end, t_start and dV_b kept), and the Courant-1 twin of each."""
    out = []
    for k in dims:
        for f in (0.7, 1.4):
            v = round(min(1.0, best[k] * f), 4) if k == "courant" else round(best[k] * f, 4)
            out.append({**best, k: v})
    return out + [{**c, "courant": 1.0} for c in out if c["courant"] < 1.0]


def specs(values: dict, reduced: bool = False) -> dict:
    """The three chapter-5 study specs with the candidate's values fixed."""
    out = {}
    for grid, study in GRIDS.items():
        data = builtin_data(study)
        data["name"] = f"{study}_{name(values)}"
        data["fixed"] = {**data.get("fixed", {}), **values}
        if grid != "operating":
            data.pop("series", None)
        if reduced:
            data["grid"] = {**REDUCED[grid], **({"zip": data["grid"]["zip"]}
                                                if "zip" in data["grid"] else {})}
        out[grid] = parse_spec(data, source=f"calibration:{grid}")
    return out


def run_candidate(values: dict, root, client, reduced: bool = False) -> pd.DataFrame:
    """Run (or resume) one candidate's three studies and score it (ch5_statements.score_all)."""
    from drillcosim.analysis.ch5_statements import Grids, score_all
    from drillcosim.studies.runner import run_study

    folder = Path(root) / name(values)
    paths = {}
    for grid, spec in specs(values, reduced).items():
        paths[grid] = folder / grid
        run_study(spec, paths[grid], client=client, progress=False)
    return score_all(Grids.from_stores(paths))


def run_calibration(root, candidates: list[dict], client=None, n_workers: int | None = None,
                    refine_best: bool = True, reduced: bool = False, log=print) -> pd.DataFrame:
    """Run and score ``candidates`` (and, with ``refine_best``, the fine stage around the
    best at Courant 1, which ``candidates`` must hold), write ranking.csv, scores.csv and calibration.md under ``root``; the ranking."""
    from drillcosim.studies.runner import _client, _shutdown

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    created = client is None
    if created:
        client, cluster = _client(None, n_workers, True)
    t0 = time.perf_counter()
    scores, done = {}, set()
    try:
        todo = list(candidates)
        for stage in ("coarse", "fine"):
            for values in todo:
                if name(values) in done:
                    continue
                done.add(name(values))
                scores[name(values)] = (stage, values, run_candidate(values, root, client, reduced))
                log(f"{stage} {name(values)}: {_counts(scores[name(values)][2])} "
                    f"({time.perf_counter() - t0:.0f} s)")
            if not refine_best or stage == "fine":
                break
            rank = ranking(scores)
            todo = refine(scores[rank.loc[rank["courant"] == 1.0, "candidate"].iloc[0]][1])
    finally:
        if created:
            _shutdown(client, cluster)
    rank = ranking(scores)
    write_outputs(root, scores, rank, time.perf_counter() - t0)
    return rank


def _counts(scored: pd.DataFrame) -> str:
    c = scored["verdict"].value_counts()
    return f"{c.get('holds', 0)} hold, {c.get('fails', 0)} fail, {c.get('not measurable', 0)} n/m"


def ranking(scores: dict) -> pd.DataFrame:
    """Candidates by statements that hold (most first), then by fewest that fail."""
    rows = []
    for cand, (stage, values, s) in scores.items():
        v = s["verdict"]
        rows.append(dict(candidate=cand, stage=stage, holds=int((v == "holds").sum()),
                         fails=int((v == "fails").sum()),
                         not_measurable=int((v == "not measurable").sum()),
                         fail_ids=" ".join(s.loc[v == "fails", "id"]),
                         na_ids=" ".join(s.loc[v == "not measurable", "id"]), **values))
    return (pd.DataFrame(rows).sort_values(["holds", "fails"], ascending=[False, True])
            .reset_index(drop=True))


def write_outputs(root: Path, scores: dict, rank: pd.DataFrame, wall_s: float) -> None:
    from drillcosim.analysis.ch5_statements import markdown_table

    rank.to_csv(root / "ranking.csv", index=False)
    table = pd.concat({c: s.set_index("id")["verdict"] for c, (_, _, s) in scores.items()}, axis=1)
    table.to_csv(root / "scores.csv")
    lines = [f"# Chapter-5 calibration ({len(scores)} candidates, {wall_s:.0f} s)", "",
             "| rank | candidate | stage | holds | fails | not measurable | fails |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {i + 1} | {r.candidate} | {r.stage} | {r.holds} | {r.fails} | {r.not_measurable} "
              f"| {r.fail_ids} |" for i, r in rank.head(15).iterrows()]
    best = rank.iloc[0]
    lines += ["", f"## Best: {best.candidate}", "", markdown_table(scores[best.candidate][2])]
    converged = rank[rank["courant"] == 1.0]
    if best["courant"] < 1.0 and len(converged):
        c = converged.iloc[0]
        lines += ["", f"## Best at Courant ~1 (no numerical diffusion of the cut surface): "
                  f"{c.candidate}", "", markdown_table(scores[c.candidate][2])]
    (root / "calibration.md").write_text("\n".join(lines) + "\n")


def compare(root, candidates: list[str]) -> str:
    """Markdown: each statement with the thesis's words and, per candidate (folder names
    under ``root``), its verdict and the measured numbers (first clause)."""
    from drillcosim.analysis.ch5_statements import STATEMENTS, Grids, score_all

    scored = [score_all(Grids.from_stores({g: Path(root) / c / g for g in GRIDS})).set_index("id")
              for c in candidates]
    head = "| statement | thesis | " + " | ".join(candidates) + " |"
    lines = [head, "|---|---|" + "---|" * len(candidates)]
    for s in STATEMENTS:
        cells = [f"**{d.loc[s.id, 'verdict']}**: {d.loc[s.id, 'measured'].split(';')[0][:110]}"
                 for d in scored]
        lines.append(f"| {s.id} ({s.figure}) | {s.comparison} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
