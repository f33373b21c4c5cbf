proheart_module(anatomy)
