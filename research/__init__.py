"""Scripts that produce a figure or a decision about jitterlab's methods (see research/README.md); none is
imported by the product (processing, server, jitterlab)."""
