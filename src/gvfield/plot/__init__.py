"""Presentation: planar and 3D figures, whole figures and GIF animations. The only subpackage that
imports matplotlib. Computation lives below; this package draws what it is given.

- :mod:`~gvfield.plot.style`: the paper's colours, line styles and markers, the legend, the axes;
- :mod:`~gvfield.plot.fields`: the composite field or one of its terms, as arrows or streamlines;
- :mod:`~gvfield.plot.boundaries`: the path, the reactive and repulsive boundaries, 𝓔, 𝓡_δ, the obstacles;
- :mod:`~gvfield.plot.equilibria`, :mod:`~gvfield.plot.trajectories`: markers of equilibria, trajectories;
- :mod:`~gvfield.plot.spatial`: level surfaces, the path curve and trajectories in ℝ³;
- :mod:`~gvfield.plot.animation`: GIFs of planar runs;
- :mod:`~gvfield.plot.figures`: whole figures (the construction figure, a scenario run's figure and GIF,
  the quality benchmark's figures).

A view is ``bounds``, an array ``(n, 2)`` of rows (low, high) per coordinate. Imports
:mod:`gvfield.switching`, :mod:`gvfield.geometry` and below.
"""
