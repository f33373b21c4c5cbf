proheart_module(mechanics)
