proheart_module(io DEPS proheart_opencv)
