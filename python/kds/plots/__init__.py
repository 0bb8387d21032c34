"""Figures (matplotlib). Every function returns a ``matplotlib.figure.Figure`` and never calls
``plt.show()``, so it works headless; save with ``fig.savefig(path)``."""
