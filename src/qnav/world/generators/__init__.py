"""Map generation: one module per kind and the registry that names them."""
