"""The closed-form legs (eq. 9–14) for any two ankle positions, and their first derivatives."""
