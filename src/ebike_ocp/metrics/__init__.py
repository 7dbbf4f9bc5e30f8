"""What a plan or a ride measures, evaluated after it is made: a coach's intensity figures
(``metrics.intensity``), the motor's heat (``metrics.motor_heat``) and whether a rider can
follow the plan's power (``metrics.followable``). Import the modules
themselves: this package imports nothing.
"""
