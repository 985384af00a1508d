"""What a clock system is: parameters, validation, TOML files, presets, matrices."""
