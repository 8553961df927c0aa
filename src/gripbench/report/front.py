"""The report's first screen and its front matter: summary, assumptions, environment.

* :func:`opening`: the title, one line of links, the key figures;
* :func:`assumptions`: what a reader needs to reproduce Fig. 3 and the timings (the flask
  reading, the inertia, what is seeded, the machine), from the scenario's defaults and
  the manifest, never typed;
* :func:`environment_section`: the environment table, the studies' wall and CPU times and
  what each ran;
* :func:`appendix`: the long tables the sections handed over (:meth:`RenderContext.to_appendix
  <gripbench.report.study.RenderContext.to_appendix>`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gripbench.report.headings import anchor
from gripbench.report.markdown import markdown_table, title
from gripbench.report.study import MANIFEST

__all__ = [
    "APPENDIX", "ASSUMPTIONS", "ENVIRONMENT", "KEY_FIGURES", "appendix", "assumptions",
    "environment_section", "opening", "seeds",
]

ASSUMPTIONS = "Assumptions"
ENVIRONMENT = "Environment and runs"
APPENDIX = "Appendix: long tables"
KEY_FIGURES = (
    ("flask_fig3_linear.png", "Fig. 3, soft-linear"),
    ("flask_fig3_elliptical.png", "Fig. 3, soft-elliptical"),
    ("speed_flask.png", "speed on the flask"),
    ("speed_growth.png", "growth with m and N"),
    ("flask_error_vs_J.png", "linearization error"),
)
"""The figures the first screen links to, when the report has them."""


def opening(manifest: dict[str, Any], seconds: float, source: str,
            figures: Iterable[Path], has_appendix: bool, has_findings: bool = True) -> str:
    """Title, one line of links, and the key figures (links, not images)."""
    quick = " (quick)" if manifest.get("quick") else ""
    links = [f"[{ASSUMPTIONS}]({anchor(ASSUMPTIONS)})",
             f"[{ENVIRONMENT}]({anchor(ENVIRONMENT)})"]
    if has_appendix:
        links.append(f"[{APPENDIX}]({anchor(APPENDIX)})")
    if has_findings:
        links.append("[findings.csv](findings.csv)")
    links.append(f"[{MANIFEST}]({MANIFEST})")
    names = {Path(f).name for f in figures}
    shown = [f"[{label}]({name})" for name, label in KEY_FIGURES if name in names]
    lines = [f"# gripbench benchmark report{quick}", "",
             f"Rendered in {seconds:.1f} s from the stored tables of {source}. "
             + " · ".join(links) + "."]
    if shown:
        lines += ["", "Key figures: " + " · ".join(shown) + "."]
    skipped = [f"`{name}` ({entry['config']['skipped']})"
               for name, entry in manifest.get("studies", {}).items()
               if isinstance(entry, dict) and isinstance(entry.get("config"), dict)
               and entry["config"].get("skipped")]
    if skipped:
        lines += ["", "Studies skipped: " + "; ".join(skipped) + "."]
    return "\n".join(lines)


def seeds(manifest: dict[str, Any]) -> dict[str, Any]:
    """Every ``seed`` of the studies' configurations, by ``study.path.to.seed``."""
    found: dict[str, Any] = {}

    def walk(value: Any, path: str) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                if "seed" in str(k).lower() and not isinstance(v, (dict, list)):
                    found[f"{path}.{k}"] = v
                else:
                    walk(v, f"{path}.{k}")
        elif isinstance(value, list):
            for i, v in enumerate(value):
                walk(v, f"{path}[{i}]")

    for name, entry in manifest.get("studies", {}).items():
        walk(entry.get("config", {}), name)
    return found


def _flask_lines() -> list[str]:
    """Return the flask's reading and default inertia, from the scenario itself."""
    from gripbench.scenarios.flask import whirling_flask

    f = whirling_flask()
    inertia = np.diag(np.asarray(f.inertia, dtype=float))
    return [
        f"- **The flask (the paper's Sec. 4, gripbench's reading).** The printed motion is "
        "not self-consistent, so gripbench reads it as: world z up, origin at the centre of "
        f"the circle the mass centre travels; the flask axis meets z at the pivot at the "
        f"angle phi = {f.phi:.4g} rad (pi/12), a = {f.a:g} m from the mass centre; "
        "orientation R(t) = Rz(Omega t) Ry(-phi) Rz(-omega_s t) with whirl "
        f"Omega = {f.whirl_rate:.4g} rad/s (2 pi) and spin omega_s = {f.spin_rate:.4g} rad/s "
        f"(2 pi/3), so w_ext has the period {f.period:g} s; gravity {f.g:g} m/s^2.",
        f"- **Inertia (the paper gives none).** Mass {f.mass:g} kg; default inertia a solid "
        "cone of base radius 40 mm and height 140 mm about its mass centre, "
        f"diag({', '.join(f'{v:.3g}' for v in inertia)}) kg m^2 (`whirling_flask("
        "inertia=...)` for another). Fig. 3 depends on it through the torque.",
        f"- **Contacts.** As printed, in mm; mu = {f.mu:g}, mu_s = {f.mu_s:g} mm (the paper's "
        "mu_s' for the elliptical model); the contact matrices are the printed G1..G3. "
        "Wrenches in N and N mm. Fig. 3: `gripbench flask --out DIR` (J = 10, K = 1).",
    ]


def assumptions(manifest: dict[str, Any]) -> str:
    """Render the section a reader needs to reproduce Fig. 3 and read the timings."""
    env = manifest.get("environment", {})
    seeded = seeds(manifest)
    seed_text = (", ".join(f"`{k}` = {v}" for k, v in seeded.items()) if seeded else
                 "none recorded in the configurations")
    machine = env.get("cpu") or "not recorded"
    lines = [f"## {ASSUMPTIONS}", "", *_flask_lines(),
             f"- **Seeded.** Random grasps and wrenches come from numpy's default_rng with "
             f"fixed seeds: {seed_text}; the sweeps' scenarios take `seed` = 0 unless their "
             f"parameters name one (see [{MANIFEST}]({MANIFEST})). Optima are reproducible; "
             "times are not.",
             f"- **Machine.** {machine}, {env.get('platform', 'platform not recorded')}, "
             f"Python {env.get('python', '?')}; load average "
             f"{env.get('load_average') or 'not recorded'} (1, 5, 15 min) as the studies "
             "began. Other work on the machine inflates every time, so ratios are measured "
             "side by side in one run, the paths taking turns."]
    return "\n".join(lines)


def _what_ran(name: str, config: Any) -> list[str]:
    """One line per study (one per sweep for the sweeps) saying what it ran."""
    def compact(value: Any) -> str:
        return json.dumps(value, sort_keys=True, separators=(", ", ": "))

    if name == "sweeps" and isinstance(config, dict) and "sweeps" in config:
        lines = []
        for sw in config["sweeps"]:
            scen = "; ".join(f"{s.get('name')} " + compact(
                {k: v for k, v in s.items() if k != "name"}) for s in sw.get("scenarios", []))
            lines.append(f"- `sweeps` / `{sw.get('label')}`: {scen}; models "
                         f"{sw.get('models') or 'all'}; J {sw.get('J')}; K {sw.get('K')}; "
                         f"methods {', '.join(sw.get('methods', []))}; modes "
                         f"{', '.join(sw.get('modes', []))}"
                         + ("" if sw.get("timing", True) else " (accuracy only, not timed)"))
        return lines
    return [f"- `{name}`: {compact(config)}"]


def environment_section(manifest: dict[str, Any]) -> str:
    """Render the environment table, each study's wall and CPU time, and what each ran."""
    env = manifest.get("environment", {})
    info = {k: env.get(k) for k in ("date", "cpu", "platform", "python", "git_commit")}
    info.update(env.get("versions", {}))
    head = pd.DataFrame({"": list(info), "value": ["not recorded" if v is None else str(v)
                                                   for v in info.values()]})
    parts = [f"## {ENVIRONMENT}", "", title("Environment"), markdown_table(head)]
    runs, ran = [], []
    for name, entry in manifest.get("studies", {}).items():
        runs.append({"study": name, "wall_time_s": entry.get("wall_time_s"),
                     "cpu_time_s": entry.get("cpu_time_s")})
        ran += _what_ran(name, entry.get("config"))
    if runs:
        parts += ["", title("Studies: wall time and CPU time (s) of each run"),
                  markdown_table(pd.DataFrame(runs), ".1f"), "",
                  "What each study ran (its configuration):", "", *ran]
    return "\n".join(parts)


def appendix(chunks: list[tuple[str, str]]) -> str:
    """Render the appendix: each long table under its own heading (the sections link here)."""
    if not chunks:
        return ""
    parts = [f"## {APPENDIX}", "",
             "The long tables of the sections above; every one is also a CSV (and LaTeX) "
             "file beside the report."]
    for heading, text in chunks:
        parts += ["", f"### {heading}", "", text]
    return "\n".join(parts)
