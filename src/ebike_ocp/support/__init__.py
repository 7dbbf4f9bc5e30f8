"""Support for every layer, importing no other part of the package: progress reports
(``support.progress``), package attributes imported on first use (``support.lazy``) and
durations as people read them (``support.durations``). Light by design: importing it loads
neither NumPy nor pandas.
"""
