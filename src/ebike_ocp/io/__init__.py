"""Files: read whole, written atomically, committed as result sets, and what reproduces them.

``io.reading``: an input file's bytes, a missing or unreadable file said as an InputError;
``io.atomic``: single files written through a temporary file and renamed into place, the
checks that an output path can be written, and a command's files committed in one
transaction (``result_set``); ``io.provenance``: the versions, the route's hash and the
command line a summary records. Import the modules themselves: this package imports nothing.
"""
