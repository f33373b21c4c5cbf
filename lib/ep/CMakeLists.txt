proheart_module(ep)
