"""Support for every layer, importing no other part of the package: progress reports
(``support.progress``), package attributes imported on first use (``support.lazy``),
durations as people read them (``support.durations``) and the cores a run may use
(``support.machine``). Light by design: importing it loads
neither NumPy nor pandas.
"""
