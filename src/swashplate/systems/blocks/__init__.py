"""The block library: one module per physical or control element (see ``systems/block.py`` for the contract).

A new block goes in a new module here: its :class:`~swashplate.systems.block.BlockSpec` (layout + kernels) and a
factory ``name(params, ...) -> Block`` that packs its parameters from a parameter set.
"""
