"""Each chapter's composition as a co-simulation system description (system files)."""
