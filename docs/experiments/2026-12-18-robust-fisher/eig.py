#!/usr/bin/env python3
"""The eigenvalues of H (fisher.json's "curvature", range units) and the three weakest directions;
with --diag A B, the relative difference of two runs' diagonals of H.
Needs numpy (Debian: python3-numpy, so run it with /usr/bin/python3)."""
import json, sys
import numpy as np

np.set_printoptions(precision=3, suppress=True, linewidth=220)
names = ['alpha', 'beta_m', 'beta_n', 'eta', 'l', 'kappa', 'sigma_c_a', 'sigma_m_s', 'sigma_m_a', 'g']
if sys.argv[1] == '--diag':
    a, b = (np.diag(np.array(json.load(open(f))['curvature'])) for f in sys.argv[2:4])
    print(' '.join('%s %.0f%%' % (n, 100 * abs(x - y) / (0.5 * (x + y))) for n, x, y in zip(names, a, b)))
    sys.exit()
for f in sys.argv[1:]:
    w, v = np.linalg.eigh(np.array(json.load(open(f))['curvature']))
    print(f, 'eigenvalues', w)
    for k in range(3):
        print('  %.3g' % w[k], ' '.join('%s %.2f' % (n, x) for n, x in zip(names, v[:, k]) if abs(x) >= 0.1))
