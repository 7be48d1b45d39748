"""Names shared by the fit's modules: JSON keys of the parameters, the key of a field."""

JSON_NAMES = {"G": "G_Pa", "Mr": "Mr_A_per_m", "chi0": "chi0"}


def hkey(H0) -> str:
    """Dictionary key of a field in the fit's JSON records: H0 in A/m, no decimals."""
    return f"{H0:.0f}"
