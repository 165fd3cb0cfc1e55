"""``coupler model ...``: each sub-action end to end (in-process), and its error messages."""
import csv
import re

import numpy as np
import pytest

from coupler.cli import main
from coupler.models.fractal import k2_from_st_co_g
from coupler.models.paper_cases import paper_case
from coupler.models.variable_nf import present_model

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    data = path.read_bytes()
    return data[:8] == PNG_MAGIC and len(data) > 5000


def _write_frames(path, params, a1=8.0, a2=0.5, a3=1.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 12000.0, 30.0)
    m = present_model(params, t, a1, a2, a3)
    j = lambda: 1.0 + 0.02 * rng.standard_normal(t.size)  # noqa: E731
    N_p = 1.0 + (m.N_p - 1.0) * j()
    D_f = params.D_p * (1.0 + (m.D_f_over_D_p - 1.0) * j())
    n_f = 1.0 + (m.n_f - 1.0) * j()
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "N_f", "N_p_mean", "D_f_mean", "D_g_mean", "n_f_mean", "n_f_lar_mean",
                    "D_f_max", "theta_big"])
        for i in range(t.size):
            w.writerow([t[i], params.N / N_p[i], N_p[i], D_f[i], 0.8 * D_f[i], n_f[i], n_f[i] + 0.2,
                        3 * D_f[i], 0.1])
    return path


def test_cases_lists_table_and_flo4(capsys):
    assert main(["model", "cases"]) == 0
    out = capsys.readouterr().out
    assert "Present model" in out and "Combined model" in out
    assert re.search(r"Flo4\s+0\.003398\s+23\.75", out)


def test_predict_writes_csv_and_figure(tmp_path, capsys):
    assert main(["model", "predict", "--case", "Flo4", "--points", "50", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "St_char=0.003398" in out and "Combined model: a1=2" in out
    with open(tmp_path / "predictions.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 50
    assert float(rows[0]["D_f_0_present"]) == pytest.approx(0.008)
    assert float(rows[0]["n_f_0_present"]) == 1.0
    assert _is_png(tmp_path / "model_comparison.png")


def test_predict_with_explicit_parameters_and_frames(tmp_path, capsys):
    frames = _write_frames(tmp_path / "frames.csv", paper_case("Flo4"))
    argv = ["model", "predict", "--Re", "5000", "--eta", "0.0264", "--rho-s", "2.65", "--Co", "6e-8",
            "--robustness", "--zhao-nf", "0", "--frames", str(frames), "--out", str(tmp_path / "o")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "G=0.286961" in out                    # 1/(Re eta^2) when --G is not given
    assert _is_png(tmp_path / "o" / "model_comparison.png")


@pytest.mark.parametrize("argv,message", [
    (["--case", "Flo4", "--G", "-0.29"], "G must be a finite number > 0"),
    (["--Re", "5000"], "give --case FloN, or --eta, --rho-s, --Co"),
    (["--case", "Flo42"], "unknown paper case"),
    (["--case", "Flo4", "--a3", "6"], "n_f > 3"),
    (["--case", "Flo4", "--frames", "/nonexistent/frames.csv"], "frames file not found"),
])
def test_predict_errors_are_clear(argv, message, tmp_path, capsys):
    assert main(["model", "predict", *argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_calibrate_recovers_coefficients(tmp_path, capsys):
    frames = _write_frames(tmp_path / "frames.csv", paper_case("Flo4"))
    assert main(["model", "calibrate", str(frames), "--case", "Flo4", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    m = re.search(r"present\s+model \(target Df\): a1 = ([\d.]+), a2 = ([\d.]+), a3 = ([\d.]+)", out)
    assert m, out
    assert [float(x) for x in m.groups()] == pytest.approx([8.0, 0.5, 1.0], rel=0.03)
    assert _is_png(tmp_path / "calibration.png") and _is_png(tmp_path / "nf_vs_Df.png")


def test_calibrate_missing_column_is_named(tmp_path, capsys):
    bad = tmp_path / "frames.csv"
    bad.write_text("time,N_p_mean,D_f_mean\n0,1,0.008\n1,2,0.01\n2,3,0.012\n")
    assert main(["model", "calibrate", str(bad), "--case", "Flo4", "--out", str(tmp_path)]) == 2
    assert "missing column(s) n_f_mean" in capsys.readouterr().err


def test_refit_k2_from_k2_values_and_frames(tmp_path, capsys):
    runs = tmp_path / "runs.csv"
    lines = ["case,k2,frames"]
    for name in ("Flo1", "Flo2", "Flo3", "Flo5", "Flo6", "Flo7", "Flo8", "Flo9", "Flo10", "Flo11",
                 "Flo12", "Flo13", "Flo14", "Flo15"):
        p = paper_case(name)
        lines.append(f"{name},{float(k2_from_st_co_g(p.St, p.Co, p.G)):.12g},")
    # Flo4's k2 from its frames (a3 chosen so that the present model's k2 is the law's)
    flo4 = paper_case("Flo4")
    a3 = float(k2_from_st_co_g(flo4.St, flo4.Co, flo4.G)) / (flo4.St_char ** -1.9 * flo4.Co_char ** 0.1 / 1.3e5)
    _write_frames(tmp_path / "flo4_frames.csv", flo4, a3=a3)
    lines.append("Flo4,,flo4_frames.csv")
    runs.write_text("\n".join(lines) + "\n")
    assert main(["model", "refit-k2", str(runs), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    m = re.search(r"k2 = ([\d.]+) St\^([-\d.]+) Co\^([-\d.]+) G\^([-\d.]+); R\^2 = ([\d.]+)", out)
    assert m, out
    c, a, b, g, r2 = (float(x) for x in m.groups())
    # 14 exact k2 and one fitted from 2 %-noise frames: the paper's law within a few %
    assert c == pytest.approx(0.44, rel=0.05) and g == pytest.approx(-1.5, abs=0.05)
    assert a == pytest.approx(-0.018, abs=0.02) and b == pytest.approx(0.096, abs=0.01)
    assert r2 > 0.99
    assert "refit of the k2(St_char, Co_char) law" in out
    assert _is_png(tmp_path / "k2_refit.png")


def test_refit_k2_needs_parameters(tmp_path, capsys):
    runs = tmp_path / "runs.csv"
    runs.write_text("k2,St,Co\n0.3,0.02,6e-8\n")
    assert main(["model", "refit-k2", str(runs)]) == 2
    assert "missing G" in capsys.readouterr().err


def test_maggi_converts_and_inverts(tmp_path, capsys):
    data = tmp_path / "maggi.csv"
    data.write_text("D_f_over_D_p,n_f_ori\n20,2.4\n60,2.0\n150,1.7\n")
    assert main(["model", "maggi", str(data), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Khelifa & Hill" in out and "k2 = 0.1157" in out
    with open(tmp_path / "maggi_converted.csv") as fh:
        rows = list(csv.DictReader(fh))
    n = [float(r["n_f"]) for r in rows]
    assert n[1] == pytest.approx(2.0)             # the characteristic point maps to itself
    assert _is_png(tmp_path / "maggi_comparison.png")
    back = tmp_path / "back"
    assert main(["model", "maggi", str(tmp_path / "maggi_converted.csv"), "--inverse", "--out", str(back)]) == 0
    with open(back / "maggi_converted.csv") as fh:
        assert [float(r["n_f_ori"]) for r in csv.DictReader(fh)] == pytest.approx([2.4, 2.0, 1.7])


def test_maggi_mismatched_a3_is_refused(capsys):
    assert main(["model", "maggi", "--G", "5", "10", "40", "--a3", "4e-6"]) == 2
    assert "one --a3 per --G" in capsys.readouterr().err


def test_model_without_action_prints_help(capsys):
    assert main(["model"]) == 2
    assert "predict" in capsys.readouterr().out


def test_parameters_from_turbulence_summary(tmp_path, capsys):
    summary = tmp_path / "summary.json"
    summary.write_text('{"case": "Tur1", "Re": 5000.0, "eta": 0.0264, "G": 0.287, "u_rms": 0.012}')
    argv = ["model", "predict", "--turbulence", str(summary), "--rho-s", "2.65", "--Co", "6e-8",
            "--points", "20", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    # eq:defination_St: 2.65/18 * (0.008/0.0264)^2 * 0.0264 * 0.012 * 5000 = 0.021412
    assert "G=0.287" in out and "St=0.02141" in out
    summary.write_text('{"Re": 5000.0, "eta": 0.0264}')
    assert main(argv) == 2
    assert "missing key(s) G, u_rms" in capsys.readouterr().err


def test_predict_clip_caps_fractal_dimension(tmp_path, capsys):
    # a3 = 6 sends the present model past n_f = 3 (an error without --clip, see above)
    assert main(["model", "predict", "--case", "Flo4", "--a3", "6", "--clip", "--points", "20",
                 "--robustness", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "predictions.csv") as fh:
        n_f = [float(r["n_f_0_present"]) for r in csv.DictReader(fh)]
    assert max(n_f) == 3.0 and min(n_f) == 1.0
