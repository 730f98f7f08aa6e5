"""camber.ocp: optimisation on top of the compiled models — fitting tyre coefficients now;
identification and manoeuvre synthesis in later issues."""
