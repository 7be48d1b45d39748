"""--rigid: 2D magnetostatics of a disc in a uniform field (analytic interior fields)."""
import numpy as np
import pytest

from maepetsc.fem import mesh as meshmod
from maepetsc.post import quantities
from tests.solve.helpers import cfg, solved_case

R = 0.01        # disc radius, m
B_HALF = 0.1    # half width of the square box, m


@pytest.fixture(scope="module")
def disc():
    return meshmod.disc_mesh(R=R, half_box=B_HALF, h_disc=R / 10, h_far=B_HALF / 5)


def interior_H(case):
    from maepetsc.post.quantities import gather_raw

    raw = gather_raw(case, case.X)
    _, cell = quantities.fields(case, raw)
    inside = case.mesh.region == 0
    area = case.mesh.cell_areas()[inside]
    H = cell["H_A_per_m"][inside]
    return (H * area[:, None]).sum(0) / area.sum(), H


# The box truncation: psi = 0 on the square instead of at infinity. For a circular box of
# radius b the exact interior field of a disc with a perturbation field ~ (R/r)^2 changes by
# the relative amount (R/b)^2 ~ 1e-2 of the perturbation; the square box lies between
# b = 0.1 and 0.14 m, so the perturbation is allowed 2 (R/B_HALF)^2 = 2% plus discretisation.
TRUNC = 2 * (R / B_HALF) ** 2


@pytest.mark.mpi
@pytest.mark.parametrize("chi0", [1.0, 3.27])
def test_linear_disc_in_uniform_field(disc, chi0):
    H0 = 20e3
    c = cfg(rigid=True, Mr=0.0, chi0=chi0, H0=H0, gravity=False)
    case = solved_case(c, mesh=disc)
    Hm, H = interior_H(case)
    exact = 2 * H0 / (2 + chi0)
    pert = abs(H0 - exact)
    assert abs(Hm[0]) < 0.005 * H0
    assert abs(Hm[1] - exact) < TRUNC * pert + 0.002 * H0, (Hm, exact)
    # uniform inside: cell values scatter little around the mean
    assert np.std(H[:, 1]) < 0.01 * H0


@pytest.mark.mpi
def test_remanent_disc_demagnetising_field(disc):
    Mr = 30e3
    c = cfg(rigid=True, Mr=Mr, chi0=0.0, H0=0.0, gravity=False)
    case = solved_case(c, mesh=disc)
    Hm, _ = interior_H(case)
    exact = -Mr / 2
    assert abs(Hm[1]) < 0.005 * Mr
    assert abs(Hm[0] - exact) < TRUNC * abs(exact) + 0.002 * Mr, (Hm, exact)
