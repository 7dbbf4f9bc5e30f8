"""What a plan or a ride measures, evaluated after it is made: a coach's intensity figures
(``metrics.intensity``) and the motor's heat (``metrics.motor_heat``). Import the modules
themselves: this package imports nothing.
"""
