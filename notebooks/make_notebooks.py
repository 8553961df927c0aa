"""Write the notebooks of this folder (run: ``python notebooks/make_notebooks.py``).

The notebooks only call gripbench; they hold no copy of its code. Each has a parameter
cell reading ``GRIPBENCH_QUICK`` (set to 1 for the small settings the tests use). They are
stored without outputs. Each ends with a *Conclusions* cell that writes its findings as
Markdown from the tables the notebook computed (no number in it is typed by hand).
``make notebooks`` executes them and writes them with their outputs as HTML into
``reports/notebooks/``.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

PARAMS = """\
# Parameters: GRIPBENCH_QUICK=1 gives small settings (used by the tests and CI).
import os
import tempfile

QUICK = os.environ.get("GRIPBENCH_QUICK", "0") not in ("", "0")
OUT = Path(os.environ.get("GRIPBENCH_NOTEBOOK_OUT") or tempfile.mkdtemp(prefix="gripbench-"))
OUT.mkdir(parents=True, exist_ok=True)
"""

SHOW = """\
def show(fig, name):
    \"\"\"Save a matplotlib Figure under OUT and display it.\"\"\"
    path = OUT / name
    fig.savefig(path, dpi=100)
    return Image(filename=str(path))
"""

FLASK = [
    new_markdown_cell(
        "# Force distribution on your own grasp: the whirling flask\n\n"
        "How to use gripbench on a grasp of your own, step by step: describe the grasp "
        "(contacts and friction model), give the external wrenches it must resist, **compile "
        "once** and **solve many**, then plot the fingertip forces. The grasp here is Zheng & "
        "Qian's soft three-fingered hand holding a whirling conical flask (their Fig. 3); "
        "replace the arrays with yours."
    ),
    new_code_cell("from pathlib import Path\n\nimport numpy as np\n"
                  "from IPython.display import Image, Markdown\n"
                  "from matplotlib.figure import Figure\n\nimport gripbench as gb"),
    new_code_cell(PARAMS + "N_POINTS = 30 if QUICK else 300\n"),
    new_code_cell(SHOW),
    new_markdown_cell(
        "## 1. The grasp\n\n"
        "Contact positions and inward unit normals as `(m, 3)` arrays (mm here), a tangent "
        "`o` per contact (optional), and a contact model: `gb.SoftFinger(mu, mu_s, model)` "
        "with `model='linear'` or `'elliptical'` (also `gb.HardFinger(mu)`, "
        "`gb.Frictionless()`; one model for all contacts or one each). A grasp can also be "
        "read from a JSON or TOML file (`gb.scenarios.load_grasp`)."
    ),
    new_code_cell(
        "s3 = np.sqrt(3)\n"
        "positions = [(16, 0, 105), (-8, -8 * s3, 105), (-8, 8 * s3, 105)]\n"
        "normals = [(-1, 0, 0), (0.5, s3 / 2, 0), (0.5, -s3 / 2, 0)]\n"
        "soft = gb.SoftFinger(mu=0.2, mu_s=0.4, model='linear')\n"
        "grasp = gb.Grasp.from_arrays(positions, normals, soft, tangents=[(0, 0, 1)] * 3)\n"
        "gb.scenarios.save_grasp(grasp, OUT / 'my_grasp.json')  # and read it back\n"
        "grasp = gb.scenarios.load_grasp(OUT / 'my_grasp.json')\n"
        "closed = gb.force_closure(grasp, J=10, K=1), gb.force_closure(grasp, exact=True)\n"
        "print('primitive wrenches:', grasp.primitive_wrenches(J=10, K=1).shape)\n"
        "print('force closure, linearized (J = 10) and exact:', closed)\n"
        "assert all(closed)"
    ),
    new_markdown_cell(
        "## 2. The wrenches\n\n"
        "An `(n, 6)` array of external wrenches `[force; torque]` on the object, in the "
        "grasp's units (N and N mm). Here: the flask's over one period of its motion."
    ),
    new_code_cell(
        "times, wrenches = gb.scenarios.whirling_flask('linear').trajectory(n_points=N_POINTS)\n"
        "wrenches.shape"
    ),
    new_markdown_cell(
        "## 3. Compile once, solve many\n\n"
        "`gb.compile` does the per-grasp work once (linearization, facet table, kept solver "
        "models); `solve_many` answers the whole array, and every answer is verified "
        "(non-negative coefficients, equilibrium, the exact cones). The paper's polar LP on "
        "the fast backend, and the exact SOCP on the true soft-finger cones beside it."
    ),
    new_code_cell(
        "lp = gb.compile(grasp, 'polar_lp', backend='fast', J=10, K=1)\n"
        "exact = gb.compile(grasp, 'socp')\n"
        "lp_sols, exact_sols = lp.solve_many(wrenches), exact.solve_many(wrenches)\n"
        "assert all(s.found for s in lp_sols + exact_sols)\n"
        "lp_total = np.array([s.total_normal_force for s in lp_sols])\n"
        "exact_total = np.array([s.total_normal_force for s in exact_sols])\n"
        "excess = (lp_total - exact_total) / exact_total\n"
        "lp_us = 1e6 * np.median([s.solve_time for s in lp_sols])\n"
        "exact_us = 1e6 * np.median([s.solve_time for s in exact_sols])\n"
        "print(f'per wrench: polar LP {lp_us:.3g} us, exact SOCP {exact_us:.3g} us')\n"
        "print(f'LP over exact total normal force: median excess {100 * np.median(excess):.3g} %')"
    ),
    new_markdown_cell(
        "## 4. Plot the fingertip forces (the paper's Fig. 3)\n\n"
        "Each solution's `forces` is an `(m, 4)` array `[f_n, f_o, f_t, f_s]` per contact; "
        "stacked over the wrenches they are an `(n, m, 4)` array to plot against time."
    ),
    new_code_cell(
        "lp_forces = np.array([s.forces for s in lp_sols])\n"
        "exact_forces = np.array([s.forces for s in exact_sols])\n"
        "fig = Figure(figsize=(9, 6), layout='constrained')\n"
        "axes = fig.subplots(2, 2, sharex=True)\n"
        "labels = ['f_n (N)', 'f_o (N)', 'f_t (N)', 'f_s (N mm)']\n"
        "for k, ax in enumerate(axes.flat):\n"
        "    for i in range(grasp.m):\n"
        "        ax.plot(times, lp_forces[:, i, k], color=f'C{i}', label=f'finger {i + 1}, LP')\n"
        "        ax.plot(times, exact_forces[:, i, k], '--', color=f'C{i}',\n"
        "                label=f'finger {i + 1}, exact')\n"
        "    ax.set_ylabel(labels[k])\n"
        "for ax in axes[1]:\n"
        "    ax.set_xlabel('t (s)')\n"
        "fig.legend(*axes[0, 0].get_legend_handles_labels(), loc='outside lower center', "
        "ncol=3, fontsize=8)\n"
        "show(fig, 'fig3_linear.png')"
    ),
    new_markdown_cell(
        "## 5. How fine a linearization?\n\n"
        "The same grasp with the elliptical model, compiled at a few resolutions `(J, K)`: "
        "each one compiled once, each solving all the wrenches. The LP optimum is never "
        "below the exact one (the polyhedral cones are inscribed)."
    ),
    new_code_cell(
        "ell = gb.Grasp.from_arrays(positions, normals, gb.SoftFinger(0.2, 0.4, 'elliptical'),\n"
        "                           tangents=[(0, 0, 1)] * 3)\n"
        "ell_exact = np.array([s.total_normal_force\n"
        "                      for s in gb.compile(ell, 'socp').solve_many(wrenches)])\n"
        "grid = [(4, 1), (10, 1), (10, 2), (10, 4)] if QUICK else [\n"
        "    (4, 1), (8, 1), (10, 1), (16, 1), (10, 2), (10, 4), (16, 4), (32, 4)]\n"
        "errors = {}\n"
        "for J, K in grid:\n"
        "    sols = gb.compile(ell, 'polar_lp', backend='fast', J=J, K=K).solve_many(wrenches)\n"
        "    total = np.array([s.total_normal_force for s in sols])\n"
        "    errors[(J, K)] = (total - ell_exact) / ell_exact\n"
        "    print(f'J = {J:2d}, K = {K}: {ell.n_primitives(J, K):3d} primitive wrenches, '\n"
        "          f'median excess {100 * np.median(errors[(J, K)]):.3g} %')"
    ),
    new_code_cell(
        "# Conclusions, written from the results above\n"
        "best = min(errors, key=lambda jk: np.median(errors[jk]))\n"
        "lowest = min(float(e.min()) for e in errors.values())\n"
        "lines = ['## Conclusions', '',\n"
        "         f'* The grasp is force-closure, linearized at J = 10 and exact: {all(closed)}.',\n"
        "         f'* Over {len(wrenches)} wrenches, compiled once, the polar LP took {lp_us:.3g} '\n"
        "         f'us per wrench and the exact SOCP {exact_us:.3g} us (solve_many, verified).',\n"
        "         f'* Soft-linear, J = 10: the LP needs {100 * np.median(excess):.3g} % more total '\n"
        "         f'normal force than the exact cones (median), at most {100 * excess.max():.3g} %.',\n"
        "         f'* Soft-elliptical: the median excess falls from '\n"
        "         f'{100 * np.median(errors[grid[0]]):.3g} % at J, K = {grid[0][0]}, {grid[0][1]} to '\n"
        "         f'{100 * np.median(errors[best]):.3g} % at {best[0]}, {best[1]}; smallest relative '\n"
        "         f'excess {lowest:.2g} (never below the exact optimum: {lowest >= -1e-6}).']\n"
        "Markdown('\\n'.join(lines))"
    ),
]

ERROR = [
    new_markdown_cell(
        "# Linearization error study\n\n"
        "How much does replacing the soft-finger cones by inscribed polyhedral cones (eq. 9, "
        "J edges per ring, K rings) cost? First the geometry of the linearized sections alone, "
        "then the excess of the LP optimum over the exact SOCP optimum on the whirling flask "
        "and on random force-closure grasps, then where the linearization refuses grasps or "
        "wrenches that the exact cones accept."
    ),
    new_code_cell("from pathlib import Path\n\nfrom IPython.display import Image\n\n"
                  "import gripbench as gb\nfrom gripbench.model import linearization_geometry as geometry\n"
                  "from gripbench.harness import metrics, plots, sweep"),
    new_code_cell(PARAMS + "Js = (4, 8) if QUICK else (4, 6, 8, 12, 16, 24, 32)\n"
                  "Ks = (1, 2) if QUICK else (1, 2, 3, 4, 6, 8)\n"
                  "N_POINTS = 12 if QUICK else 100\n"),
    new_code_cell(SHOW),
    new_markdown_cell(
        "## Geometry of the linearized section\n\n"
        "rho is the largest factor with rho S inside the polytope; the volume fraction is "
        "vol(P) / vol(S). Neither depends on mu or mu_s. Only nested refinements "
        "(J -> 2J, K -> 2K) are guaranteed to enlarge the polytope."
    ),
    new_code_cell(
        "models = {'soft-linear': gb.SoftFinger(0.2, 0.4, 'linear'),\n"
        "          'soft-elliptical': gb.SoftFinger(0.2, 0.4, 'elliptical')}\n"
        "geo = geometry.geometry_table(models, Js, Ks)\n"
        "geo.pivot_table(index=['model', 'K'], columns='J', values='rho').round(4)"
    ),
    new_code_cell("geo.pivot_table(index=['model', 'K'], columns='J', "
                  "values='volume_fraction').round(4)"),
    new_markdown_cell("## Error of the LP optimum on the flask"),
    new_code_cell(
        "config = sweep.SweepConfig((sweep.ScenarioSpec.make('flask', n_points=N_POINTS),),\n"
        "                           J=Js, K=Ks,\n"
        "                           methods=sweep.parse_methods(['polar_lp/highs', 'socp']))\n"
        "flask_rows = sweep.run_sweep(config, progress=False)\n"
        "metrics.error_pivot(flask_rows, scenario='flask', model='elliptical', "
        "method='polar_lp/highs')"
    ),
    new_code_cell("show(plots.plot_error_vs_J(flask_rows, scenario='flask'), "
                  "'flask_error_vs_J.png')"),
    new_markdown_cell(
        "Nested refinement never raises the LP optimum; a non-nested one may. Count the "
        "wrenches where the finer grid did worse:"
    ),
    new_code_cell(
        "opt = flask_rows[(flask_rows.method == 'polar_lp/highs') & (flask_rows.model == "
        "'elliptical')].pivot_table(index='wrench', columns=['J', 'K'], values='optimum')\n"
        "pairs = [((j, k), (2 * j, k)) for j in Js for k in Ks if 2 * j in Js]\n"
        "pairs += [((j, k), (j, 2 * k)) for j in Js for k in Ks if 2 * k in Ks]\n"
        "worse = {f'{a} -> {b}': int((opt[b] > opt[a] * (1 + 1e-9)).sum()) for a, b in pairs}\n"
        "assert not any(worse.values())\n"
        "worse"
    ),
    new_markdown_cell("## Random force-closure grasps"),
    new_code_cell(
        "m = [3, 10] if QUICK else [2, 3, 5, 10, 20, 50]\n"
        "config = sweep.SweepConfig(\n"
        "    (sweep.ScenarioSpec.make('random', m=m, n_grasps=1 if QUICK else 3, "
        "n_wrenches=4 if QUICK else 10,\n"
        "                            models=['linear', 'elliptical', 'mixed']),),\n"
        "    J=(4, 8) if QUICK else (4, 8, 16), K=(1, 2) if QUICK else (1, 2, 4),\n"
        "    methods=sweep.parse_methods(['primal_lp/highs', 'socp/clarabel']),\n"
        ")\n"
        "random_rows = sweep.run_sweep(config, progress=False)\n"
        "metrics.error_summary(random_rows, by=('model', 'J', 'K'))"
    ),
    new_code_cell("metrics.closure_disagreements(random_rows, by=('model', 'J', 'K'))"),
    new_code_cell(
        "# Conclusions, written from the results above\n"
        "from IPython.display import Markdown\n\n"
        "geo_lo, geo_hi = geo.loc[geo.J.idxmin()], geo.loc[geo.volume_fraction.idxmax()]\n"
        "flask_err = metrics.error_summary(flask_rows, by=('model', 'J', 'K'))\n"
        "rand_err = metrics.error_summary(random_rows, by=('model', 'J', 'K'))\n"
        "dis = metrics.closure_disagreements(random_rows, by=('model', 'J', 'K'))\n"
        "lines = ['## Conclusions', '',\n"
        "         f\"* Geometry: the linearized section keeps {geo.volume_fraction.min():.3g} to \"\n"
        "         f\"{geo.volume_fraction.max():.3g} of the exact section's volume on this grid \"\n"
        "         f\"(the largest, {geo_hi.volume_fraction:.3g}, for {geo_hi.model} at J = {geo_hi.J}, \"\n"
        "         f\"K = {geo_hi.K}).\"]\n"
        "for model, part in flask_err.groupby('model'):\n"
        "    a, b = part.loc[part.J.idxmin()], part.loc[part['median'].idxmin()]\n"
        "    lines.append(f'* Flask, soft-{model}: the median excess of the LP optimum is '\n"
        "                 f\"{100 * a['median']:.3g} % at J = {a.J}, K = {a.K} and falls to \"\n"
        "                 f\"{100 * b['median']:.3g} % at J = {b.J}, K = {b.K}.\")\n"
        "lines.append(f'* Nested refinements that raised the optimum: {sum(worse.values())} '\n"
        "             f'(over {len(worse)} pairs of resolutions).')\n"
        "w = rand_err.loc[rand_err['max'].idxmax()]\n"
        "lines.append(f\"* Random grasps: the largest excess is {100 * w['max']:.3g} % \"\n"
        "             f\"({w.model}, J = {w.J}, K = {w.K}); median over all LP rows \"\n"
        "             f\"{100 * random_rows[random_rows.formulation == 'primal_lp'].rel_error.median():.3g} %.\")\n"
        "lines.append(f\"* The linearization refused {int(dis.fc_no_exact_yes.sum())} grasps \"\n"
        "             f\"and {int(dis.unbalanced_exact_yes.sum())} wrenches that the exact cones \"\n"
        "             f\"accept (of {int(dis.exact_balanced.sum())} exactly balanced).\")\n"
        "Markdown('\\n'.join(lines))"
    ),
]


def gradients_cells() -> list:
    """The cells of ``grasp_gradients.ipynb``: contacts moved by gradient steps on a sphere."""
    return [
        new_markdown_cell(
            "# Moving contacts by gradients: the flask's peak force and the exact epsilon\n\n"
            "gripbench differentiates its answers (`problem.sensitivity`, "
            "`grasp_quality(..., gradient=True)`). Here the flask's three soft fingers slide "
            "over a sphere through their contact points (centre on the flask's axis at the "
            "fingers' height) by projected gradient steps with backtracking "
            "(`gripbench.analysis.placement`), to (a) lower the largest total normal force "
            "needed over the flask's trajectory (exact SOCP, Danskin over the trajectory) and "
            "(b) raise the exact epsilon."
        ),
        new_code_cell("from pathlib import Path\n\nimport numpy as np\nimport pandas as pd\n"
                      "import matplotlib.pyplot as plt\n"
                      "from IPython.display import Image, Markdown\n\nimport gripbench as gb\n"
                      "from gripbench.analysis.placement import (epsilon_quality, peak_force,\n"
                      "                                          sphere_steps)"),
        new_code_cell(PARAMS + "N_POINTS = 12 if QUICK else 100\nFORCE_STEPS = 3 if QUICK "
                      "else 15\nEPS_STEPS = 2 if QUICK else 8\nEPS_TOL = 1e-3 if QUICK else "
                      "1e-6\nREPEATS = 5 if QUICK else 50\n"),
        new_code_cell(SHOW),
        new_code_cell(
            "flask = gb.scenarios.whirling_flask('elliptical')\n"
            "start = flask.grasp\n"
            "_, wrenches = flask.trajectory(N_POINTS)\n"
            "center = start.centroid.copy()\n"
            "radius = float(np.linalg.norm(start.contacts[0].position - center))\n"
            "print('sphere centre', center, 'radius', radius, 'mm;', len(wrenches), "
            "'wrenches')"
        ),
        new_markdown_cell("## (a) The largest total normal force over the trajectory"),
        new_code_cell(
            "force_run = sphere_steps(start, center, radius, peak_force(wrenches), "
            "n_steps=FORCE_STEPS, step=2.0)\n"
            "force_table = pd.DataFrame({'step': range(len(force_run.values)), "
            "'peak_total_normal_force_N': force_run.values,\n"
            "                            'solve_s': force_run.solve_times, "
            "'gradient_s': force_run.gradient_times})\n"
            "force_table"
        ),
        new_markdown_cell("## (b) The exact epsilon (torque scale = the sphere's radius)"),
        new_code_cell(
            "eps_run = sphere_steps(start, center, radius, epsilon_quality(radius, exact=True, "
            "tol=EPS_TOL),\n"
            "                       n_steps=EPS_STEPS, step=2.0, maximize=True)\n"
            "eps_table = pd.DataFrame({'step': range(len(eps_run.values)), 'epsilon': "
            "eps_run.values,\n"
            "                          'epsilon_s': eps_run.solve_times, 'gradient_s': "
            "eps_run.gradient_times})\n"
            "eps_table"
        ),
        new_code_cell(
            "fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))\n"
            "axes[0].plot(force_table.step, force_table.peak_total_normal_force_N, 'o-')\n"
            "axes[0].set(xlabel='accepted step', ylabel='peak total normal force (N)', "
            "title='(a) lower the peak force')\n"
            "axes[1].plot(eps_table.step, eps_table.epsilon, 'o-', color='C1')\n"
            "axes[1].set(xlabel='accepted step', ylabel='exact epsilon', title='(b) raise "
            "the epsilon')\n"
            "fig.tight_layout()\n"
            "show(fig, 'gradient_steps.png')"
        ),
        new_code_cell(
            "fig = plt.figure(figsize=(10, 4.5))\n"
            "u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 15))\n"
            "sphere = [center[0] + radius * np.cos(u) * np.sin(v), center[1] + radius * "
            "np.sin(u) * np.sin(v),\n"
            "          center[2] + radius * np.cos(v)]\n"
            "for k, (title, run) in enumerate((('(a) peak force', force_run), ('(b) epsilon', "
            "eps_run))):\n"
            "    ax = fig.add_subplot(1, 2, k + 1, projection='3d')\n"
            "    ax.plot_wireframe(*sphere, color='0.85', linewidth=0.5)\n"
            "    for grasp, style, label in ((run.grasps[0], 'o', 'before'), (run.grasps[-1], "
            "'^', 'after')):\n"
            "        P = np.array([c.position for c in grasp.contacts])\n"
            "        N = np.array([c.normal for c in grasp.contacts])\n"
            "        ax.scatter(*P.T, marker=style, s=50, label=label)\n"
            "        ax.quiver(*P.T, *(6 * N).T, color='k', linewidth=0.8)\n"
            "    ax.set_title(title)\n"
            "    ax.legend()\n"
            "fig.tight_layout()\n"
            "show(fig, 'grasp_before_after.png')"
        ),
        new_markdown_cell("## Time per gradient beside time per solve (one wrench, the flask)"),
        new_code_cell(
            "import time\n\n"
            "problem = gb.compile(start, 'socp')\n"
            "w = wrenches[len(wrenches) // 3]\n"
            "problem.sensitivity(w)  # first call: the force-closure check, kept per problem\n"
            "solve_s, sens_s = [], []\n"
            "for _ in range(REPEATS):\n"
            "    t0 = time.perf_counter(); sol = problem.solve(w); t1 = time.perf_counter()\n"
            "    problem.sensitivity(w, solution=sol); t2 = time.perf_counter()\n"
            "    solve_s.append(t1 - t0); sens_s.append(t2 - t1)\n"
            "timing = pd.DataFrame({'what': ['solve (socp/clarabel)', 'sensitivity (all "
            "parameters)'],\n"
            "                       'median_ms': [1e3 * np.median(solve_s), 1e3 * "
            "np.median(sens_s)]})\n"
            "timing['ratio_to_solve'] = timing.median_ms / timing.median_ms[0]\n"
            "timing"
        ),
        new_code_cell(
            "fa, fb = force_table.peak_total_normal_force_N.iloc[0], "
            "force_table.peak_total_normal_force_N.iloc[-1]\n"
            "ea, eb = eps_table.epsilon.iloc[0], eps_table.epsilon.iloc[-1]\n"
            "moved = max(float(np.linalg.norm(a.position - b.position)) for a, b in "
            "zip(force_run.grasps[0].contacts, force_run.grasps[-1].contacts))\n"
            "lines = ['## Conclusions', '',\n"
            "         f'* (a) {len(force_table) - 1} accepted gradient steps lowered the peak "
            "total normal force over the trajectory from {fa:.3f} N to {fb:.3f} N '\n"
            "         f'({100 * (fa - fb) / fa:.1f} % less), the contacts moving by up to "
            "{moved:.2f} mm on the sphere ({force_run.rejected} step(s) halved).',\n"
            "         f'* (b) {len(eps_table) - 1} accepted steps raised the exact epsilon "
            "from {ea:.5f} to {eb:.5f} ({100 * (eb - ea) / ea:.1f} % more).',\n"
            "         f'* One sensitivity of the flask (all parameters, its own re-solve "
            "included) took {timing.median_ms[1]:.2f} ms, '\n"
            "         f'{timing.ratio_to_solve[1]:.1f} times one solve ({timing.median_ms[0]:.2f}"
            " ms; median of {REPEATS}, measured on a loaded machine).',\n"
            "         f'* Along the trajectory a step cost {force_table.solve_s.mean() * "
            "len(wrenches):.3f} s of solves for {len(wrenches)} wrenches and '\n"
            "         f'{force_table.gradient_s.mean():.3f} s for the gradient at the worst "
            "one (with the per-grasp force-closure check).']\n"
            "Markdown('\\n'.join(lines))"
        ),
    ]


def write(name: str, cells: list) -> Path:
    """Write one notebook (python3 kernel, no outputs)."""
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    path = HERE / name
    nbformat.write(nb, path)
    return path


NOTEBOOKS: dict[str, list] = {
    "flask_reproduction.ipynb": FLASK,
    "linearization_error.ipynb": ERROR,
}
"""Every notebook of this folder, by file name: add yours here (a list of cells)."""


def main() -> None:
    """Write every notebook of :data:`NOTEBOOKS`."""
    for name, cells in NOTEBOOKS.items():
        print(write(name, cells))
    print(write("grasp_gradients.ipynb", gradients_cells()))


if __name__ == "__main__":
    main()
