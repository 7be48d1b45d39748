"""Names shared by the fit's modules: JSON keys of the parameters, the key of a field."""

JSON_NAMES = {"G": "G_Pa", "Mr": "Mr_A_per_m", "chi0": "chi0"}
# with the elastic laws' shape parameters
ALL_JSON_NAMES = JSON_NAMES | {"C01": "C01_Pa", "C20": "C20_Pa", "C30": "C30_Pa", "Jm": "Jm"}
# parameters estimated as their logarithm (positive, of relative precision)
LOG_PARAMS = ("G", "Jm")


def hkey(H0) -> str:
    """Dictionary key of a field in the fit's JSON records: H0 in A/m, no decimals."""
    return f"{H0:.0f}"
