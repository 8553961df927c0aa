"""Analyses of a grasp beyond one force distribution: force checks, friction needs, sensitivities.

Nothing here is imported by ``import gripbench``; each module loads its solvers on first use.
"""
