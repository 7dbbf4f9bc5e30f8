"""Checks of a problem and of a plan, independent of the method that made the plan.

``checks.feasibility``: a certain cause of infeasibility found before any solve (the speed
floor on a climb); ``checks.reintegration``: a plan re-integrated at a fine step and its
constraints audited; ``checks.assist``: a plan against its e-bike's assist rules. A solver may
ask ``checks.feasibility`` why a problem has no solution; it never imports its auditors
(``checks.reintegration``, ``checks.assist``). Import the modules themselves: this package imports
nothing.
"""
