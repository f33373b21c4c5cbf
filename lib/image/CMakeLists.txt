proheart_module(image DEPS proheart_nifti proheart_gdcm)
