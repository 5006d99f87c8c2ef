"""The Action Manager (first paper, II-B3): actions as compositions of skills over a world model."""
