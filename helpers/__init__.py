"""Tested helper package for the companion notebooks to *A Notebook on Control System*.

One module per chapter topic; notebooks import from here and only explain, call and plot.

Modules
-------
matrix_algebra
    Appendix A: operators, Kronecker/stacking, partitioned matrices, quadratic forms,
    matrix calculus, each as a numerically checked identity.
numdiff
    Central finite differences (gradient, Jacobian, Hessian, time derivative) used to
    check the matrix-calculus identities of A.4 and, later, the optimality conditions.
validation
    Argument checks that raise ``ValueError`` naming the argument and the condition.
widgets
    Small shared pieces of the widget pattern (slider factories, readout capture).
seedmap
    The list of the seed's 137 numbered equations and the ``make seedmap`` summary.
"""

__version__ = "0.1.0"
