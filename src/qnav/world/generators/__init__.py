"""Map generation: one module per kind, the helpers they share, and the registry that names them.

- :mod:`~qnav.world.generators.registry`: the kinds by name (:data:`MAP_KINDS`), their
  parameters, :func:`generate` and the ``KIND:WxH[:name=value,...]`` spec strings.
- :mod:`~qnav.world.generators.random_field` (``random``), :mod:`~qnav.world.generators.rooms`,
  :mod:`~qnav.world.generators.maze`, :mod:`~qnav.world.generators.corridors`,
  :mod:`~qnav.world.generators.hall`: one kind each.
- :mod:`~qnav.world.generators.regions`: the size check every kind starts with and the cut to
  one free region it ends with.
"""
