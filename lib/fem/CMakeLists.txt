proheart_module(fem DEPS proheart_cholmod)
