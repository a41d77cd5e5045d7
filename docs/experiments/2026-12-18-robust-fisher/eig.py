#!/usr/bin/env python3
import json,sys,numpy as np
np.set_printoptions(precision=3,suppress=True,linewidth=220)
names=['alpha','beta_m','beta_n','eta','l','kappa','sigma_c_a','sigma_m_s','sigma_m_a','g']
for f in sys.argv[1:]:
  d=json.load(open(f));H=np.array(d['curvature'])
  w,V=np.linalg.eigh(H)
  print(f, 'eig', w)
  for k in range(3): print('  ', '%.3g'%w[k], V[:,k])
  print('  sqrt diag', np.sqrt(np.abs(np.diag(H))))
