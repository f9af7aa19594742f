"""Every source of the data a method's discriminator is trained against: the failure generators
(the paper's and others), the reference sets loaded from files or shipped, and the failures a
run finds in its own episodes (its own failed episodes, or failures relative to the run)."""
