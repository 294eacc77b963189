"""Episode file formats: CoIN-Bench and TextNav (habitat y-up JSON), readers and writers."""
