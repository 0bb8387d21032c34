"""The paper's published results, as data (read by :mod:`kds.paper`)."""
