"""Each vehicle's equations of motion, derived symbolically in the thesis's chapter-4 steps (sympy).

:func:`agv_mj.equations.derive.derive` builds the derivation,
:mod:`agv_mj.equations.generate` turns it into code (a third, independent
right-hand side, and exact Jacobians), :mod:`agv_mj.equations.render` prints
it as Markdown, LaTeX or JSON. Importing this package imports nothing else.
"""
