"""Analyses of a grasp beyond one force distribution: closure, quality, checks, sensitivities.

Force closure (linearized or exact), quality metrics and their brackets, force checks,
friction needs and the sensitivities of an answer. ``import gripbench`` loads the
force-closure tests (:mod:`.closure`) and the quality metrics (:mod:`.quality`), which
import no solver; each module loads its solvers on first use, and the other modules load
when first used (``gb.sensitivity``, ``gb.check_forces``, ...).
"""
