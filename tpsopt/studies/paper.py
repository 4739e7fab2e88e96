"""The reference paper's study, reproduced from the design files under ``problems/paper/``.

Each sub-folder is one of the paper's studies (its Figs. 7-13 and Table 2). :func:`run_study`
simulates every file; :func:`table2_comparison` and :func:`claims` set tpsopt's numbers beside the
paper's, with the tolerances of the tests, and say where the paper is inconsistent.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from tpsopt.design.schema import load_design, read_yaml
from tpsopt.names import JOINTS, bowstringing_column
from tpsopt.solvers.loading import LoadingResult, simulate, tension_key

STUDIES = {
    "table2": "Table 2 of the paper, row by row",
    "fdp-grid": "FDP, one pulley per phalanx: A2, A4, TAP at P/C/D (Figs. 7-9)",
    "fds-grid": "FDS, one pulley: A2 and TAP at P/C/D (Fig. 10)",
    "c-pulley-height": "stiff vs flexible C-pulleys and their heights (Fig. 8a)",
    "c-pulley-location": "C-pulley locations (Fig. 8b)",
    "a-pulley-width": "A-pulley widths, with and without C-pulleys (Fig. 8c)",
    "a-pulley-height": "A-pulley heights, with and without C-pulleys (Fig. 8d)",
    "combined": "FDP alone, FDS alone, both (Fig. 11)",
    "literature": "designs from robotic hands and surgery (Fig. 13)",
}
ROF_TOL_DEG = 1.5
BW_TOL_MM = 0.15
PS_TOL_MPA = 0.1
# Deviations the specification of the model lists, with their own tolerance.
KNOWN_DEVIATIONS = {
    (5, "rof_5N"): (3.0, "tpsopt's CD~-CD~-D flexes 1.6 deg more at 5 N than the paper's"),
    (2, "rof_8N"): (3.0, "tpsopt's DIP reaches its limit near 7 N, not at 6.4 N, so 267.5 deg, not 270"),
}
FLEXIBLE_STRESS_NOTE = ("not comparable: for a taut flexible pulley the paper's equations give zero bending and "
                        "sigma_net <= 2T/(wD) (1.6 MPa at 8 N for w = 1 mm), below the paper's value")


@dataclass
class Study:
    """Every configuration's loading result, by path relative to the study's root."""

    root: Path
    results: dict[str, LoadingResult]

    def get(self, relative: str) -> LoadingResult:
        return self.results[relative]

    def folder(self, name: str) -> dict[str, LoadingResult]:
        return {Path(k).stem: v for k, v in self.results.items() if k.startswith(f"{name}/")}


def report_tensions(design) -> list[float]:
    return sorted({5.0, 8.0, design.loading.tension_N})


def run_study(root="problems/paper", literature="problems/literature") -> Study:
    """Simulate every design file under ``root`` and the literature designs (spec files skipped),
    each reporting its ROF at 5 N, 8 N and its own tension."""
    root = Path(root)
    files = {str(p.relative_to(root)): p for p in sorted(root.rglob("*.yaml"))}
    if literature is not None:
        files.update({f"literature/{p.name}": p for p in sorted(Path(literature).glob("*.yaml"))
                      if "requirements" not in read_yaml(p)})
    results = {}
    for key, path in files.items():
        design = load_design(path)
        results[key] = simulate(design, at=report_tensions(design))
    return Study(root, results)


def configurations(study: Study) -> pd.DataFrame:
    """One row per configuration: ROF at 5 and 8 N, Bw and where, PS and where, lock tensions."""
    rows = []
    for rel, result in study.results.items():
        s = result.summary
        rows.append({
            "study": rel.split("/")[0],
            "file": rel,
            "name": s["name"],
            "tension_N": s["tension_N"],
            "rof_5N_deg": s["rof_deg"].get("5.0"),
            "rof_8N_deg": s["rof_deg"].get("8.0"),
            "rof_at_tension_deg": s["rof_deg"].get(tension_key(s["tension_N"])),
            "bowstringing_mm": s["bowstringing_mm"],
            "bowstringing_joint": s["bowstringing_joint"],
            **{bowstringing_column(j): v for j, v in s["bowstringing_by_joint_mm"].items()},
            "pulley_stress_MPa": s["pulley_stress_MPa"],
            "pulley_stress_at": s["pulley_stress_at"],
            **{f"lock_{j}_N": s["lock_tension_N"].get(j) for j in JOINTS},
            "converged": s["converged"],
        })
    return pd.DataFrame(rows)


def read_reference(path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def table2_comparison(study: Study, reference) -> pd.DataFrame:
    """Each Table 2 row: the paper's value, tpsopt's, the difference and whether it is within tolerance."""
    out = []
    for row in reference:
        n = int(row["row"])
        result = study.get(f"table2/row{n:02d}.yaml")
        s = result.summary
        high = tension_key(s["tension_N"])
        pulley = row["ps_pulley"]
        flexible = next(p.flexible for p in result.design.pulleys if p.name == pulley)
        items = [
            ("rof_5N", "ROF at 5 N (deg)", float(row["rof_5N_deg"]), s["rof_deg"]["5.0"], ROF_TOL_DEG),
            ("rof_8N", f"ROF at {high} N (deg)", float(row["rof_8N_deg"]), s["rof_deg"][high], ROF_TOL_DEG),
            ("bw", f"Bw at {row['bw_joint']} (mm)", float(row["bw_mm"]),
             s["bowstringing_by_joint_mm"][row["bw_joint"]], BW_TOL_MM),
            ("ps", f"PS at {pulley} (MPa)", float(row["ps_MPa"]), s["stress_by_pulley_MPa"][pulley], PS_TOL_MPA),
        ]
        for key, label, paper, got, tol in items:
            note = ""
            if (n, key) in KNOWN_DEVIATIONS:
                tol, note = KNOWN_DEVIATIONS[n, key]
            within = abs(got - paper) <= tol
            if key == "ps" and flexible:
                within, note = None, FLEXIBLE_STRESS_NOTE
            if key == "bw" and s["bowstringing_joint"] != row["bw_joint"]:
                note = (f"the paper leaves MCP out here; with it, Bw is {s['bowstringing_mm']:.2f} mm at "
                        f"{s['bowstringing_joint']}")
            out.append({"row": n, "config": row["config"], "quantity": label, "paper": paper,
                        "tpsopt": round(got, 3), "difference": round(got - paper, 3), "tolerance": tol,
                        "within_tolerance": within, "note": note})
    return pd.DataFrame(out)


def _claim(text, paper, got, agrees, note=""):
    return {"claim": text, "paper": paper, "tpsopt": got, "agrees": bool(agrees), "note": note}


def claims(study: Study) -> pd.DataFrame:
    """Claims of the paper's text that the model can check, with both numbers."""
    return pd.DataFrame([*_grid_claims(study), *_c_pulley_claims(study), *_combined_claims(study),
                         *_fds_claims(study), *_literature_claims(study)])


# Designs whose ROF is equal to 1e-6 deg tie (floating-point noise of about 1e-12 deg would decide
# otherwise): a tie goes to the lower bowstringing, then the lower pulley stress, then the name.
TIE_DIGITS = 6


def best_design(summaries: dict, keys=None, tension: str = "8.0") -> str:
    """The key of the best of ``summaries`` (loading summaries by design name) by ROF at ``tension``,
    ties broken by the stated rule (lower Bw, then lower PS, then the name)."""
    def rank(k):
        s = summaries[k]
        return (-round(s["rof_deg"][tension], TIE_DIGITS), round(s["bowstringing_mm"], TIE_DIGITS),
                round(s["pulley_stress_MPa"], TIE_DIGITS), k)

    return min(summaries if keys is None else keys, key=rank)


def _grid_claims(study: Study) -> list[dict]:
    """The 27 one-pulley FDP designs: the best, and the orthosis example of the Discussion."""
    grid = {k.replace("-", ""): r.summary for k, r in study.folder("fdp-grid").items()}
    rof8 = {k: s["rof_deg"]["8.0"] for k, s in grid.items()}
    best = max(rof8.values())
    top = sorted(k for k, v in rof8.items() if v > best - 0.1)
    out = [_claim("C-C-C and C-C-D give the highest ROF of the 27 FDP designs at 8 N", "256 deg",
                  f"{best:.1f} deg ({', '.join(top)})", abs(best - 256) <= ROF_TOL_DEG and top == ["CCC", "CCD"])]

    def best_within(limit):
        k = best_design(grid, [k for k in rof8 if round(grid[k]["bowstringing_mm"], 1) <= limit])
        return k, rof8[k]

    for limit, paper in ((9.0, 210), (10.0, 225)):
        k, v = best_within(limit)
        note = ""
        if abs(v - paper) > ROF_TOL_DEG:
            near = best_design(grid, [kk for kk in rof8 if abs(rof8[kk] - paper) <= ROF_TOL_DEG])
            note = (f"the {paper} deg design {near} has Bw {grid[near]['bowstringing_mm']:.2f} mm, over the limit; "
                    "Bw read to 0.1 mm as the paper does")
        out.append(_claim(f"orthosis: best P/C/D FDP design at 8 N with Bw <= {limit:g} mm", f"{paper} deg",
                          f"{v:.1f} deg ({k})", abs(v - paper) <= ROF_TOL_DEG, note))
    return out


def _c_pulley_claims(study: Study) -> list[dict]:
    """Stiff against flexible C-pulleys of two heights (the paper's Fig. 8)."""
    out = []
    c = study.folder("c-pulley-height")
    for tag, h, rof, bw, ps in (("stiff", 2, 222, 6.5, 6.3), ("stiff", 4.5, 235, 8.7, 14.3),
                                ("flexible", 2, 238, None, None), ("flexible", 4.5, 256, None, None)):
        s = c[f"{tag}-h{h:g}"].summary
        got_bw = max(v for j, v in s["bowstringing_by_joint_mm"].items() if j != "MCP")
        text = f"CD-CD-C, e = 4 mm, {tag} C-pulleys, h_c = {h:g} mm"
        if bw is None:
            out.append(_claim(text, f"{rof} deg", f"{s['rof_deg']['8.0']:.1f} deg",
                              abs(s["rof_deg"]["8.0"] - rof) <= ROF_TOL_DEG))
        else:
            agrees = (abs(s["rof_deg"]["8.0"] - rof) <= ROF_TOL_DEG and abs(got_bw - bw) <= BW_TOL_MM
                      and abs(s["pulley_stress_MPa"] - ps) <= PS_TOL_MPA)
            out.append(_claim(text, f"{rof} deg, Bw {bw} mm, PS {ps} MPa",
                              f"{s['rof_deg']['8.0']:.1f} deg, Bw {got_bw:.2f} mm, PS {s['pulley_stress_MPa']:.2f} MPa",
                              agrees, "Bw without MCP, as the paper's Fig. 8a"))
    fl = [c[f"flexible-h{h:g}"].summary for h in (0.5, 2, 4.5)]
    ps_max = max(s["pulley_stress_MPa"] for s in fl)
    bw_max = max(max(v for j, v in s["bowstringing_by_joint_mm"].items() if j != "MCP") for s in fl)
    out.append(_claim("flexible C-pulleys, h_c <= 4.5 mm: PS below 1.8 MPa and Bw below 9.8 mm", "< 1.8 MPa, < 9.8 mm",
                      f"{ps_max:.2f} MPa, {bw_max:.2f} mm", ps_max < 1.8 and bw_max < 9.85))
    return out


def _combined_claims(study: Study) -> list[dict]:
    """The recommended CD~-CD~-C design with the FDP alone and with both tendons."""
    out = []
    comb = study.folder("combined")
    fdp = comb["CD~-CD~-C-FDP"].summary
    both = comb["CD~=CD~=C-both"].summary
    full_fdp = max(fdp["lock_tension_N"].values()) if len(fdp["lock_tension_N"]) == 3 else float("nan")
    full_both = max(both["lock_tension_N"].values()) if len(both["lock_tension_N"]) == 3 else float("nan")
    out.append(_claim("CD~-CD~-C: full flexion (270 deg) with the FDP alone", "10.1 N", f"{full_fdp:.2f} N",
                      abs(full_fdp - 10.1) <= 0.05))
    out.append(_claim("CD~=CD~=C: full flexion with both tendons at equal tension", "6.4 N each",
                      f"{full_both:.2f} N each", abs(full_both - 6.4) <= 0.05))
    r = comb["CD~-CD~-C-FDP"]
    rof55 = float(simulate(r.design, tension_N=r.design.loading.tension_N, at=[5.5]).summary["rof_deg"]["5.5"])
    out.append(_claim("Discussion: CD~-CD~-C offers 210 deg at 5.5 N", "210 deg", f"{rof55:.1f} deg",
                      abs(rof55 - 210) <= ROF_TOL_DEG,
                      f"the same design matches the paper at 5 N ({fdp['rof_deg']['5.0']:.1f} vs 176 deg) and at "
                      f"8 N ({fdp['rof_deg']['8.0']:.1f} vs 256 deg), so 210 deg at 5.5 N is not on its curve"))
    fdp_full = simulate(r.design, tension_N=10.1).summary
    both_full = simulate(comb["CD~=CD~=C-both"].design, tension_N=6.4).summary
    out.append(_claim("pulley stress: both tendons at 6.4 N each vs the FDP alone at 10.1 N", "2.8 vs 2.2 MPa",
                      f"{both_full['pulley_stress_MPa']:.2f} vs {fdp_full['pulley_stress_MPa']:.2f} MPa", False,
                      FLEXIBLE_STRESS_NOTE))
    return out


def _fds_claims(study: Study) -> list[dict]:
    """The 9 one-pulley FDS designs."""
    fds = {k.replace("-", ""): r.summary for k, r in study.folder("fds-grid").items()}
    k = best_design(fds)
    s = fds["CC"]
    return [_claim("FDS: C-C- gives the highest ROF of the 9, with Bw 13.6 mm and PS 0.8 MPa",
                      "176 deg, 13.6 mm, 0.8 MPa",
                      f"{s['rof_deg']['8.0']:.1f} deg, {s['bowstringing_mm']:.2f} mm, {s['pulley_stress_MPa']:.2f} MPa "
                      f"(best: {k})",
                      abs(s["rof_deg"]["8.0"] - 176) <= ROF_TOL_DEG and abs(s["bowstringing_mm"] - 13.6) <= BW_TOL_MM
                      and abs(s["pulley_stress_MPa"] - 0.8) <= PS_TOL_MPA
                      and abs(fds[k]["rof_deg"]["8.0"] - s["rof_deg"]["8.0"]) < 0.1)]


def _literature_claims(study: Study) -> list[dict]:
    """The literature designs of the paper's Fig. 13."""
    out = []
    lit = study.folder("literature")
    s = lit["i-C-C-C-delph-nycz"].summary
    out.append(_claim("literature (i) C-C-C, w_a = 4 mm: Bw above the 9 mm limit by", "3.2 mm",
                      f"{s['bowstringing_mm'] - 9:.2f} mm", abs(s["bowstringing_mm"] - 9 - 3.2) <= BW_TOL_MM))
    s = lit["ii-D-D-C-bajaj"].summary
    out.append(_claim("literature (ii) D-D-C, w_a = 2 mm: ROF at 10 N", "about 225 deg",
                      f"{s['rof_deg']['10.0']:.1f} deg", abs(s["rof_deg"]["10.0"] - 225) <= 3.0))
    s3 = lit["iii-PD-PD-C-jung-xu"].summary
    out.append(_claim("literature (iii) PD-PD-C: ROF at 10 N, lower than (ii)", "215 deg",
                      f"{s3['rof_deg']['10.0']:.1f} deg", abs(s3["rof_deg"]["10.0"] - 215) <= 3.0,
                      "the paper says its parameters for cases (i)-(iv) are estimates"))
    return out


def summary_text(table2: pd.DataFrame, claim_table: pd.DataFrame, configurations_table: pd.DataFrame) -> str:
    """The short report ``reproduce`` prints."""
    lines = [f"{len(configurations_table)} configurations simulated "
             f"({int(configurations_table['converged'].sum())} converged)."]
    comparable = table2[table2["within_tolerance"].notna()]
    rows_ok = comparable.groupby("row")["within_tolerance"].all()
    lines.append(f"Table 2: {int(rows_ok.sum())} of {len(rows_ok)} rows within tolerance on every comparable quantity "
                 f"(ROF {ROF_TOL_DEG} deg, Bw {BW_TOL_MM} mm, stiff-pulley PS {PS_TOL_MPA} MPa; "
                 f"{len(KNOWN_DEVIATIONS)} listed deviations within 3 deg).")
    for prefix, label in (("ROF", "ROF"), ("Bw", "bowstringing"), ("PS", "pulley stress (stiff pulleys)")):
        sub = comparable[comparable["quantity"].str.startswith(prefix)]
        worst = sub.iloc[int(np.argmax(np.abs(sub["difference"].to_numpy())))]
        lines.append(f"  largest {label} deviation: {worst['difference']:+.2f} (row {worst['row']}, "
                     f"{worst['quantity']}: paper {worst['paper']:g}, tpsopt {worst['tpsopt']:.2f})")
    flexible = table2[table2["within_tolerance"].isna()]
    lines.append(f"  {len(flexible)} flexible-pulley stresses not comparable (the paper's equations bound them "
                 "below its numbers).")
    lines.append("Claims of the paper's text:")
    for _, c in claim_table.iterrows():
        mark = "agrees " if c["agrees"] else "DIFFERS"
        lines.append(f"  [{mark}] {c['claim']}: paper {c['paper']}, tpsopt {c['tpsopt']}"
                     + (f" ({c['note']})" if c["note"] and not c["agrees"] else ""))
    return "\n".join(lines)
