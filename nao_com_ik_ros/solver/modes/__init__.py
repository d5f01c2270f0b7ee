"""The solves of one request: the paper's stance (``paper_mode``) and every other stance
(``stance_modes``)."""
