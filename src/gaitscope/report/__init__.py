"""HTML report of a trial or cohort, with plots."""
