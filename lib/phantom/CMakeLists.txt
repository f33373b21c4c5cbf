proheart_module(phantom)
