"""Every command × every kind of bad input, one module per command (a package, so the modules share ``kit``)."""
