"""The paper's studies (``railhunt paper``)."""
