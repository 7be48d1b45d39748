"""``solve --steps`` (docs/saturation.md, high fields): every accepted continuation step's tip and
smallest det F in the solid cells and the air, against the solve's own result at the last step."""
import json
import re

from tests.helpers import run_cli, serial_only

LINE = re.compile(r"^step H0 +(\S+) kA/m: tip u = \((\S+), (\S+)\) mm, min J2 solid (\S+), air (\S+) at "
                  r"\((\S+), (\S+)\) mm, (\d+) its$")


@serial_only
def test_solve_steps_end_at_the_result(tmp_path):
    f = tmp_path / "r.json"
    p, _ = run_cli(["solve", "--h-beam", "2.5", "--box", "240", "240", "360", "--path-h-beam", "0", "--H0", "60000",
                    "--steps", "--json", str(f)])
    assert p.returncode == 0, p.stderr[-2000:]
    steps = [LINE.match(ln) for ln in p.stdout.splitlines() if ln.startswith("step H0")]
    assert len(steps) >= 3 and all(steps), p.stdout
    rows = [[float(x) for x in m.groups()] for m in steps]
    H = [r[0] for r in rows]
    assert H == sorted(H) and H[-1] == 60.0
    res = json.loads(f.read_text())
    last = rows[-1]
    assert abs(last[1] - res["tip_ux_mm"]) < 6e-4 and abs(last[2] - res["tip_uz_mm"]) < 6e-4
    # the solve's min J2 is the smallest over all cells: the smaller of the two printed
    assert abs(min(last[3], last[4]) - res["min_J2"]) < 6e-4
    # the fold grows with the field: the air's smallest det F falls step by step (measured 0.993 ... 0.860)
    assert all(b[4] <= a[4] for a, b in zip(rows, rows[1:])) and rows[-1][4] < rows[0][4]
    # the worst air cell lies in the box (reference position, mm)
    assert all(-240 <= r[5] <= 300 and abs(r[6]) <= 360 for r in rows)
