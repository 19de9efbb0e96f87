"""Independent reference fit for modeling/footprint_model_test: numpy.linalg.lstsq
(LAPACK gelsd, SVD) on the same scaled monomial basis as brushlab.

usage: lstsq_fit.py IN.csv OUT.txt ORDER_D ORDER_THETA
IN.csv: header, then pressure_mm, inclination_deg, 16 coordinates per row.
OUT.txt: 16 rows of P coefficients, column i*(n+1)+j = a_ij.
"""
import sys

import numpy as np


def main():
    path_in, path_out, m, n = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    data = np.loadtxt(path_in, delimiter=",", skiprows=1)
    d, t, y = data[:, 0], data[:, 1], data[:, 2:]
    sd = 2.0 * (d - d.min()) / (d.max() - d.min()) - 1.0
    st = 2.0 * (t - t.min()) / (t.max() - t.min()) - 1.0
    x = np.column_stack([sd**i * st**j for i in range(m + 1) for j in range(n + 1)])
    a, _, _, _ = np.linalg.lstsq(x, y, rcond=None)
    np.savetxt(path_out, a.T, fmt="%.17g")


if __name__ == "__main__":
    main()
