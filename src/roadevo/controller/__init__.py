"""The brain: the 25-6-7 CTRNN of the paper and its 243-gene genotype."""
