proheart_module(analysis)
