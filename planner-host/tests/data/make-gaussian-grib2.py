# Writes gaussian.rules for grib_filter: u and v of NCAR uvt.nc (January 1988) at 100, 70, 50, 30 hPa on
# ecCodes' regular_gg N32 sample (128 x 64, rows north to south, columns from 0 E), gh a known function.
import math, re, sys
text = open(sys.argv[1]).read()
def var(name):
    body = text.split('data:',1)[1].split(f' {name} =', 1)[1].split(';', 1)[0]
    return [float(x) for x in re.split(r'[,\s]+', body.strip()) if x]
lats = var('lat')  # south to north
U, V = var('U'), var('V')  # (time=1, lev=14, lat=64, lon=128), lon from -180
levels = [1000, 850, 700, 500, 400, 300, 250, 200, 150, 100, 70, 50, 30, 10]
# US Standard Atmosphere 1976 geopotential height of the pressure, gpm, rounded (11-20 km isothermal
# 216.65 K, 20-32 km +1 K/km; R = 287.053 J/(kg K), g0 = 9.80665).
def h_std(p):
    R, g = 287.053, 9.80665
    if p >= 54.7489:
        return 11000 + R * 216.65 / g * math.log(226.321 / p)
    return 20000 + 216.65 / 0.001 * ((p / 54.7489) ** (-R * 0.001 / g) - 1)
out = []
def field(values):
    return '{' + ','.join(f'{v:.7g}' for v in values) + '}'
for p in (100, 70, 50, 30):
    k = levels.index(p)
    rows = range(63, -1, -1)  # north first
    def grib_order(a):
        return [a[(k * 64 + j) * 128 + (i + 64) % 128] for j in rows for i in range(128)]
    gh = [round(h_std(p)) + 2.0 * lats[j] for j in rows for i in range(128)]
    for name, values in (('gh', gh), ('u', grib_order(U)), ('v', grib_order(V))):
        out.append(f'set shortName = "{name}"; set level = {p}; set dataDate = 19880101; set dataTime = 0;\n'
                   f'set bitsPerValue = 16;\nset values = {field(values)};\nwrite "uvt-1988-01-n32-gaussian.grib2";\n')
    print(p, round(h_std(p)), file=sys.stderr)
open('gaussian.rules', 'w').write('\n'.join(out))
