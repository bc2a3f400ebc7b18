"""PNG figures drawn from the results of runs, studies and sweeps (nothing re-run).

One module per kind of result: :mod:`~toolkit.figures.tracking` (a
circle-tracking study: the paper's Figs 4-9 and more),
:mod:`~toolkit.figures.robustness` (the robustness study: Figs 10-12
analogues, chattering, the heat map) and :mod:`~toolkit.figures.sweep` (a
sweep's results table, Monte Carlo distributions and failure rates);
:mod:`~toolkit.figures.style` holds what they share. Only the programs
(``toolkit.cli``) and the examples import this layer; matplotlib is
imported where a figure is made, and pyplot and the user's backend are
never touched.
"""
