"""What a solve returns: the status, the single and batch results, the stance fields."""
