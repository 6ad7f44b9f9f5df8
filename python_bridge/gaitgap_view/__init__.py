"""Build a Rerun recording from gaitgap's MCAP episode logs, with a ready layout (started by `gaitgap view`)."""
