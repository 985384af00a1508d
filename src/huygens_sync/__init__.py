"""huygens-sync: do coupled escapement-driven pendulum clocks synchronize?"""
