"""The Skills Manager (first paper, II-B2): skills with one lifecycle, run through the execution protocols."""
