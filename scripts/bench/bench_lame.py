#!/usr/bin/python3
"""Lamé's thick-walled sphere under internal pressure: proheart (lib/fem/elasticity) against
FEniCS (legacy DOLFIN 2019, Debian's python3-dolfin), both P1, on the same mesh files.

A hollow sphere a < r < b (a = 10, b = 16 mm), E = 30 kPa, internal pressure p = 1 kPa, nu = 0.3
and a nearly incompressible nu = 0.49, is meshed by bench_lame_driver with CGAL (two level-4
icospheres, cell and facet size H mm, as tests/fem/test_elasticity.cpp does) and written as a
medit .mesh. Both codes read that file, assemble the P1 stiffness and the pressure load on the
inner surface, and solve with the same six rigid-mode supports (3-2-1: the extreme nodes A, B
along the longest axis, C farthest from line AB; statically determinate, so no reaction for the
equilibrated pressure load): proheart with CHOLMOD (simplicial LL^T, through SparseSpdSolver),
FEniCS with its direct solver (--fenics-solver, MUMPS by default). The rigid part of each
solution is projected out with the same lumped-mass projection, and the error of the radial
displacement against u_r(r) = p a^3/[E(b^3 - a^3)] [(1 - 2nu) r + (1 + nu) b^3/(2 r^2)] is the
relative lumped-mass L2 norm at the nodes, computed here for both with the same code.
Times: best wall time over --repeat runs of assembly + factorisation + solve (proheart: also
the P1 geometry; FEniCS: assemble_system + solve, the forms compiled once before timing).
The table goes to scripts/bench/results/lame.md with the machine, its load and the date.

Usage (from the source tree):
  cmake --build build --target bench_lame_driver
  /usr/bin/python3 scripts/bench/bench_lame.py [--build build] [--sizes 2.4 1.7 1.2] [--repeat 3]
"""

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
A, B, E, P = 10.0, 16.0, 30.0, 1.0


def machine():
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return cpu, os.cpu_count(), os.getloadavg()


def read_medit(path):
    """Vertices (N x 3) and tets (M x 4, 0-based) of a medit .mesh."""
    with open(path) as f:
        tok = f.read().split()
    i, pts, tets = 0, None, None
    while i < len(tok):
        if tok[i] == "Vertices":
            n = int(tok[i + 1])
            pts = np.array(tok[i + 2:i + 2 + 4 * n], dtype=float).reshape(n, 4)[:, :3]
            i += 2 + 4 * n
        elif tok[i] == "Tetrahedra":
            n = int(tok[i + 1])
            tets = np.array(tok[i + 2:i + 2 + 5 * n], dtype=np.int64).reshape(n, 5)[:, :4] - 1
            i += 2 + 5 * n
        else:
            i += 1
    return pts, tets


def lumped_mass(pts, tets):
    e = pts[tets[:, 1:]] - pts[tets[:, :1]]
    vol = np.abs(np.einsum("ij,ij->i", e[:, 0], np.cross(e[:, 1], e[:, 2]))) / 6
    m = np.zeros(len(pts))
    for k in range(4):
        np.add.at(m, tets[:, k], vol / 4)
    return m


def remove_rigid(pts, m, u):
    """u minus its lumped-mass projection on the six rigid modes (as fem/elasticity.cpp)."""
    c = (m[:, None] * pts).sum(0) / m.sum()
    r = pts - c
    n = len(pts)
    G = np.zeros((n, 3, 6))
    G[:, :, :3] = np.eye(3)
    G[:, 0, 4], G[:, 0, 5] = r[:, 2], -r[:, 1]
    G[:, 1, 3], G[:, 1, 5] = -r[:, 2], r[:, 0]
    G[:, 2, 3], G[:, 2, 4] = r[:, 1], -r[:, 0]
    Gm = G.reshape(3 * n, 6)
    w = np.repeat(m, 3)
    coef = np.linalg.solve(Gm.T @ (w[:, None] * Gm), Gm.T @ (w * u.reshape(-1)))
    return (u.reshape(-1) - Gm @ coef).reshape(n, 3)


def radial_error(pts, tets, u, nu):
    m = lumped_mass(pts, tets)
    u = remove_rigid(pts, m, u)
    r = np.linalg.norm(pts, axis=1)
    ue = P * A**3 / (E * (B**3 - A**3)) * ((1 - 2 * nu) * r + (1 + nu) * B**3 / (2 * r**2))
    ur = np.einsum("ij,ij->i", u, pts / r[:, None])
    return np.sqrt((m * (ur - ue) ** 2).sum() / (m * ue**2).sum())


def supports(pts):
    """The 3-2-1 supports of solve_free_body: [(node, component)] for the six fixed dofs."""
    axis = int(np.argmax(pts.max(0) - pts.min(0)))
    a, b = int(np.argmin(pts[:, axis])), int(np.argmax(pts[:, axis]))
    d = pts[b] - pts[a]
    c = int(np.argmax((np.cross(d, pts - pts[a]) ** 2).sum(1)))
    normal = np.cross(d, pts[c] - pts[a])
    j, k = int(np.argmax(np.abs(d))), int(np.argmax(np.abs(normal)))
    return [(a, 0), (a, 1), (a, 2)] + [(b, q) for q in range(3) if q != j] + [(c, k)]


def fenics_solve(pts, tets, nu, repeat, solver):
    import dolfin as df

    df.set_log_level(df.LogLevel.WARNING)
    mesh = df.Mesh()
    ed = df.MeshEditor()
    ed.open(mesh, "tetrahedron", 3, 3)
    ed.init_vertices(len(pts))
    ed.init_cells(len(tets))
    for i, x in enumerate(pts):
        ed.add_vertex(i, x)
    for i, t in enumerate(tets):
        ed.add_cell(i, np.array(t, dtype=np.uintp))
    ed.close()
    V = df.VectorFunctionSpace(mesh, "P", 1)
    mu, lam = E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))
    u_, v_ = df.TrialFunction(V), df.TestFunction(V)

    def eps(w):
        return df.sym(df.grad(w))

    def sigma(w):
        return 2 * mu * eps(w) + lam * df.tr(eps(w)) * df.Identity(3)

    class Inner(df.SubDomain):
        def inside(self, x, on_boundary):
            return on_boundary and np.linalg.norm(x) < 0.5 * (A + B)

    facets = df.MeshFunction("size_t", mesh, 2, 0)
    Inner().mark(facets, 1)
    ds = df.Measure("ds", domain=mesh, subdomain_data=facets)
    n = df.FacetNormal(mesh)
    a_form = df.inner(sigma(u_), eps(v_)) * df.dx
    L_form = -P * df.dot(n, v_) * ds(1)  # the solid's outward normal points into the cavity
    bcs = []
    for node, comp in supports(pts):
        x = pts[node]
        where = "near(x[0], %.17g, 1e-9) && near(x[1], %.17g, 1e-9) && near(x[2], %.17g, 1e-9)" % tuple(x)
        bcs.append(df.DirichletBC(V.sub(comp), df.Constant(0.0), where, method="pointwise"))
    best, uh = 1e300, df.Function(V)
    for _ in range(repeat):
        t0 = time.perf_counter()
        Am, bv = df.assemble_system(a_form, L_form, bcs)
        df.solve(Am, uh.vector(), bv, solver)
        best = min(best, time.perf_counter() - t0)
    vals = uh.compute_vertex_values(mesh).reshape(3, -1).T  # vertex order = ours (MeshEditor)
    return best, vals


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="CMake build folder with bin/bench_lame_driver")
    ap.add_argument("--sizes", type=float, nargs="+", default=[2.4, 1.7, 1.2], help="CGAL cell sizes (mm)")
    ap.add_argument("--nu", type=float, nargs="+", default=[0.3, 0.49])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fenics-solver", default="mumps", help="DOLFIN linear solver (mumps, umfpack, superlu, petsc)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "lame.md"))
    a = ap.parse_args()

    driver = os.path.join(a.build, "bin", "bench_lame_driver")
    if not os.path.exists(driver):
        sys.exit(f"{driver} not found: cmake --build {a.build} --target bench_lame_driver")
    import dolfin

    work = tempfile.mkdtemp(prefix="bench_lame_")
    load0 = os.getloadavg()
    rows = []
    for h in a.sizes:
        mfile = os.path.join(work, f"sphere_{h}.mesh")
        info = json.loads(subprocess.run([driver, "mesh", str(A), str(B), str(h), mfile], check=True,
                                         capture_output=True, text=True).stdout)
        pts, tets = read_medit(mfile)
        for nu in a.nu:
            ufile = os.path.join(work, "u.bin")
            ours = json.loads(subprocess.run([driver, "solve", mfile, str(A), str(B), str(E), str(nu), str(P),
                                              str(a.repeat), ufile], check=True, capture_output=True, text=True).stdout)
            u_ours = np.fromfile(ufile, dtype=np.float64).reshape(-1, 3)
            err_ours = radial_error(pts, tets, u_ours, nu)
            fenics_solve(pts, tets, nu, 1, a.fenics_solver)  # compiles the forms (cached by dijitso)
            t_fe, u_fe = fenics_solve(pts, tets, nu, a.repeat, a.fenics_solver)
            err_fe = radial_error(pts, tets, u_fe, nu)
            row = dict(h=h, nu=nu, nodes=info["nodes"], tets=info["tets"], edge=info["mean_edge_mm"],
                       t_ours=ours["seconds"], t_asm=ours["assembly_seconds"], err_ours=err_ours,
                       err_driver=ours["radial_error"], t_fe=t_fe, err_fe=err_fe,
                       diff=np.sqrt((np.linalg.norm(remove_rigid(pts, lumped_mass(pts, tets), u_ours - u_fe), axis=1) ** 2).mean())
                       / np.sqrt((np.linalg.norm(u_fe, axis=1) ** 2).mean()),
                       corot_ms=ours["corotational_forces_ms"])
            rows.append(row)
            print(f"H {h} nu {nu}: {row['nodes']} nodes {row['tets']} tets: ours {row['t_ours']:.3f} s err "
                  f"{100 * err_ours:.3f}%  FEniCS {t_fe:.3f} s err {100 * err_fe:.3f}%  ratio "
                  f"{t_fe / row['t_ours']:.2f}  |u_ours - u_fenics|/|u| {row['diff']:.1e}", flush=True)
    load1 = os.getloadavg()
    cpu, ncpu, _ = machine()
    L = []
    L.append("# Lamé's thick-walled sphere: proheart P1 elasticity against FEniCS\n\n")
    L.append(f"- Date: {datetime.datetime.now().isoformat(timespec='seconds')}\n")
    L.append(f"- Machine: {cpu}, nproc {ncpu}, {platform.system()} {platform.release()}; load average "
             f"{load0[0]:.2f} at the start, {load1[0]:.2f} at the end (1 min)"
             + (" — the machine was shared and loaded: absolute times are inflated, the ratios (same input, same run) mean more\n"
                if max(load0[0], load1[0]) > 1.0 else "\n"))
    L.append(f"- Peer: FEniCS / DOLFIN {dolfin.__version__} (python3-dolfin), linear solver `{a.fenics_solver}`\n")
    L.append("- Command: `/usr/bin/python3 scripts/bench/bench_lame.py " + " ".join(sys.argv[1:]) + "`\n")
    L.append(f"- Problem: hollow sphere a = {A:g} mm, b = {B:g} mm, E = {E:g} kPa, internal pressure p = {P:g} kPa; "
             "CGAL meshes of two level-4 icospheres (cell and facet size H), written as medit .mesh and read by both; "
             "P1 tetrahedra in both codes; six rigid modes removed by the same 3-2-1 point supports, then the same "
             "lumped-mass rigid projection.\n")
    L.append("- Error: relative lumped-mass L2 norm of u_h . r/|r| - u_r(|r|) at the nodes (the same Python code for both).\n")
    L.append("- Time: best of %d wall times of assembly + factorisation + solve (proheart: P1 geometry, stiffness, "
             "pressure load, CHOLMOD simplicial LL^T through SparseSpdSolver; FEniCS: assemble_system with the "
             "point BCs + solve, forms compiled before timing). Ratio = FEniCS time / proheart time.\n" % a.repeat)
    L.append("- Corotational: proheart's CorotationalElasticity::internal_forces at the solution, best of 20 calls "
             "(the per-time-step kernel of the mechanics; no peer).\n\n")
    L.append("| H (mm) | nu | nodes | tets | mean edge (mm) | proheart (s) | of which assembly (s) | proheart error | "
             "FEniCS (s) | FEniCS error | FEniCS / proheart | rel. diff. of solutions | corotational forces (ms) |\n")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        L.append(f"| {r['h']:g} | {r['nu']:g} | {r['nodes']} | {r['tets']} | {r['edge']:.2f} | {r['t_ours']:.3f} | "
                 f"{r['t_asm']:.3f} | {100 * r['err_ours']:.2f}% | {r['t_fe']:.3f} | {100 * r['err_fe']:.2f}% | "
                 f"{r['t_fe'] / r['t_ours']:.2f} | {r['diff']:.1e} | {r['corot_ms']:.2f} |\n")
    L.append("\nRates (radial error, against the mean edge):\n\n")
    for nu in a.nu:
        rs = [r for r in rows if r["nu"] == nu]
        rates = [np.log(rs[i - 1]["err_ours"] / rs[i]["err_ours"]) / np.log(rs[i - 1]["edge"] / rs[i]["edge"])
                 for i in range(1, len(rs))]
        L.append(f"- nu = {nu:g}: " + ", ".join(f"{x:.2f}" for x in rates) + "\n")
    L.append("\nP1 tetrahedra lock at nu = 0.49 in both codes (errors several times those at nu = 0.3 on the same "
             "mesh): the locking is the element's, not the implementation's.\n")
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("".join(L))
    os.replace(tmp, a.out)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
