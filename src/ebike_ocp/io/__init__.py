"""Files: written atomically, committed as result sets, and what reproduces them.

``io.atomic``: single files written through a temporary file and renamed into place, and the
checks that an output path can be written; ``io.result_set``: a command's files committed in
one transaction; ``io.provenance``: the versions, the route's hash and the command line a
summary records. Import the modules themselves: this package imports nothing.
"""
