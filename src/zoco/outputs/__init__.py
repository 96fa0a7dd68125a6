"""What runs write: result directories (`results`), datasets (`dataset`, `dataset_reader`) and
progress lines (`progress`)."""
