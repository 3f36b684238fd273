"""Gymnasium environments, one file per version (registered by ``import slip_gym``)."""
