"""YAML configuration files shipped with slip_gym (``configs/<group>/<name>.yaml``)."""
