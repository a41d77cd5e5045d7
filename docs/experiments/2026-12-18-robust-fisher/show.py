#!/usr/bin/env python3
import json,sys
names=['alpha','beta_m','beta_n','eta','l','kappa','sigma_c_a','sigma_m_s','sigma_m_a','g']
for f in sys.argv[1:]:
    d=json.load(open(f))
    print(f, '%.0f s'%d['seconds'], ' '.join('%s %.3g±%.2g%s'%(n,d['bound_percent_of_range'][n],d['bound_sd_percent'][n] if d['bound_sd_percent'][n] is not None else -1,'' if d['resolved'][n] else '?') for n in names))
