"""camber.ocp: fitting, identification and manoeuvre synthesis (built in later issues)."""
