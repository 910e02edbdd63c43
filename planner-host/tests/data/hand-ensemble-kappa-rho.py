# The hand computation of planner-host/tests/grib2_ensemble.rs: the goal cell (35.6 N, 263.7 E, 19 400 m) of
# the GFS scenario on gefs-3members-2p5deg-strat.grib2, from the values ecCodes prints, independently of
# the planner: bilinear, gh -> geometric metres, linear in height per member, then the members' mean,
# von Mises kappa (Best-Fisher) and rho (speeds' coefficient of variation). Run: python3 hand-ensemble-kappa-rho.py
import math
# grib_get -F "%.6f" -l LAT,LON,1 -p perturbationNumber,shortName,level -w level=70/50 gefs-3members-2p5deg-strat.grib2
# corners nw=37.5,262.5 ne=37.5,265 sw=35,262.5 se=35,265; per member: (gh70, gh50, u70, v70, u50, v50)
v = {
 0: {'nw': (18478.6, 20541.8, 14.6, 6.4, 2.7, 5.4), 'ne': (18492.6, 20556.0, 14.2, 6.5, 3.6, 6.2),
     'sw': (18504.1, 20543.9, 10.4, 6.4, -1.8, 4.7), 'se': (18517.4, 20557.5, 8.5, 6.3, -2.4, 6.0)},
 1: {'nw': (18478.6, 20541.8, 19.725, 5.099998, 4.899995, 4.339999), 'ne': (18492.6, 20556.0, 19.225, 5.199998, 5.999995, 4.939999),
     'sw': (18504.1, 20543.9, 14.525, 5.099998, -0.700005, 3.739999), 'se': (18517.4, 20557.5, 12.125, 4.999998, -1.500005, 4.839999)},
 2: {'nw': (18478.6, 20541.8, 13.129999, 9.4, 2.419998, 8.399998), 'ne': (18492.6, 20556.0, 12.829999, 9.5, 3.219998, 9.199998),
     'sw': (18504.1, 20543.9, 9.329999, 9.4, -1.580002, 7.699998), 'se': (18517.4, 20557.5, 7.629999, 9.3, -2.180002, 8.999998)},
}
ti, tj = (263.7 - 262.5) / 2.5, (37.5 - 35.6) / 2.5
def bil(k, c): return (1-ti)*(1-tj)*c['nw'][k] + ti*(1-tj)*c['ne'][k] + (1-ti)*tj*c['sw'][k] + ti*tj*c['se'][k]
R = 6356766.0
geo = lambda h: R*h/(R-h)
winds = []
for m in (0, 1, 2):
    c = v[m]
    z70, z50 = geo(bil(0, c)), geo(bil(1, c))
    t = (19400 - z70) / (z50 - z70)
    e = bil(2, c) + t*(bil(4, c) - bil(2, c))
    n = bil(3, c) + t*(bil(5, c) - bil(3, c))
    winds.append((e, n))
    print(f"member {m}: z70 {z70:.3f} z50 {z50:.3f} east {e:.6f} north {n:.6f}")
me = sum(w[0] for w in winds)/3; mn = sum(w[1] for w in winds)/3
sp = [math.hypot(*w) for w in winds]
ux = sum(w[0]/s for w, s in zip(winds, sp)); uy = sum(w[1]/s for w, s in zip(winds, sp))
rbar = math.hypot(ux, uy)/3
if rbar < 0.53: k = 2*rbar + rbar**3 + 5*rbar**5/6
elif rbar < 0.85: k = -0.4 + 1.39*rbar + 0.43/(1-rbar)
else: k = 1/(rbar**3 - 4*rbar**2 + 3*rbar)
ms = sum(sp)/3; s = math.sqrt(sum((x-ms)**2 for x in sp)/2)
print(f"mean ({me:.6f}, {mn:.6f}) speeds {[round(x,6) for x in sp]} Rbar {rbar:.9f} kappa {k:.6f} rho {s/ms:.6f}")
