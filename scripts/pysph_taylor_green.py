#!/usr/bin/env python3
"""PySPH 1.0b2 taylor_green output scored with our definitions: L2 of velocity over the
particles divided by max|v_exact(t)| = exp(bt), and the decay rate as the least-squares slope
of ln KE over 0 < t <= t_s. In the PySPH venv:
  python -m pysph.examples.taylor_green --nx 50 --tf 2.0 --re 100 -d OUT --pfreq 100 [--scheme edac]
  python scripts/pysph_taylor_green.py OUT
"""
import glob, numpy as np, sys
from pysph.solver.utils import load
files = sorted(glob.glob(sys.argv[1] + '/taylor_green_*.npz'), key=lambda f: int(f.split('_')[-1].split('.')[0]))
re = 100.0; b = -8*np.pi**2/re
T, K, L2 = [], [], {}
for f in files:
    d = load(f); fl = d['arrays']['fluid']; t = d['solver_data']['t']
    x, y, u, v = fl.x, fl.y, fl.u, fl.v
    T.append(t); K.append(0.5*np.mean(u*u+v*v))
    e = np.exp(b*t)
    ue = -e*np.cos(2*np.pi*x)*np.sin(2*np.pi*y); ve = e*np.sin(2*np.pi*x)*np.cos(2*np.pi*y)
    L2[round(t,6)] = np.sqrt(np.mean((u-ue)**2+(v-ve)**2))/e
T, K = np.array(T), np.array(K)
for te in (1.0, 2.0):
    m = (T > 0) & (T <= te*(1+1e-9))
    s = np.polyfit(T[m], np.log(K[m]), 1)[0]
    near = min(L2, key=lambda k: abs(k-te))
    print(f"{sys.argv[1]}: t={te}: decay slope {s:.4f} exact {2*b:.4f} err {(s-2*b)/(2*b):+.4f}; L2 at t={near:.4f}: {L2[near]:.4f}; n={len(files)}, particles {len(x)}")
