"""Writes the research test teams (research/teams/*.toml). Plain Python, no numpy.

Rings of n robots: a thin regular n-gon plate, robots at its corners, neighbours 0.45 m apart
(as in hexagon6), 0.0833 kg of payload per robot (the paper's share, 250 g / 3), inertia of a
thin regular polygon plate: J_zz = m R²/6 (1 + 2 cos²(π/n)), J_xx = J_yy = J_zz/2.
"""
import math, os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "teams")
T = 0.011  # half thickness: attach points on top, contacts below


def polygon(n, R, mass, name, desc, drag):
    jz = mass * R * R / 6.0 * (1 + 2 * math.cos(math.pi / n) ** 2)
    # corners counter-clockwise, robots clockwise seen from above
    corners = [(R * math.cos(2 * math.pi * k / n), R * math.sin(2 * math.pi * k / n)) for k in range(n)]
    cw = corners[::-1]
    lines = [f'extends = "circle"', f'name = "{name}"', f'description = "{desc}"', "",
             "[estimation]", 'pose = "kabsch"', "", "[payload]", f"mass = {mass}",
             f"inertia = [{math.ceil(jz/2*1e6)/1e6:.6f}, {math.ceil(jz/2*1e6)/1e6:.6f}, {math.floor(jz*1e6)/1e6:.6f}]   # thin regular {n}-gon plate, R = {R:.4f} m",
             f"drag = {{ linear = 0.0, quadratic = {drag} }}",
             "contact_points = [" + ", ".join(f"[{x:.6f}, {y:.6f}, {-T}]" for x, y in cw) + "]", ""]
    for x, y in cw:
        lines += ["[[team.robots]]", f"attach_point = [{x:.6f}, {y:.6f}, {T}]", "cable_length = 0.5", ""]
    return "\n".join(lines)


def write(name, text):
    with open(os.path.join(OUT, name + ".toml"), "w") as f:
        f.write(text)


# The five-robot pentagon of examples/five_robots.py: 0.45 kg, corner radius 0.4 m.
write("pentagon5", polygon(5, 0.4, 0.45, "pentagon5", "examples/five_robots.py: 0.45 kg pentagonal plate, 0.4 m corner radius", 0.02))
for n, drag in [(8, 0.06), (12, 0.1), (24, 0.2)]:
    R = 0.45 / (2 * math.sin(math.pi / n))
    mass = round(0.25 / 3 * n, 3)
    write(f"ring{n}", polygon(n, R, mass, f"ring{n}", f"{n} robots at the corners of a {mass} kg regular {n}-gon plate", drag))

def circle_robots(lengths, masses=None):
    rho = [(-0.154, 0.267, 0.011), (0.308, 0.0, 0.011), (-0.154, -0.267, 0.011)]
    out = []
    for k, (r, l) in enumerate(zip(rho, lengths)):
        out += ["[[team.robots]]", f"attach_point = [{r[0]}, {r[1]}, {r[2]}]", f"cable_length = {l}"]
        if masses and masses[k] is not None:
            m = masses[k]
            s = m / 0.25
            out += [f"mass = {m}", f"inertia = [{0.000601*s:.7f}, {0.000589*s:.7f}, {0.001076*s:.7f}]"]
        out.append("")
    return "\n".join(out)

for l in (0.35, 0.7):
    tag = str(l).replace(".", "")
    write(f"circle_l{tag}", f'extends = "circle"\nname = "circle_l{tag}"\n\n' + circle_robots([l] * 3))
write("circle_l05", 'extends = "circle"\nname = "circle_l05"\n')
write("heavy_robot", 'extends = "circle"\nname = "heavy_robot"\n# robot 1 30 % heavier (mass and inertia)\n\n' + circle_robots([0.5] * 3, [0.325, None, None]))
write("payload045", 'extends = "circle"\nname = "payload045"\n\n[payload]\nmass = 0.45\n'
      f'inertia = [{0.00625*1.8:.6f}, {0.00625*1.8:.6f}, {0.01246*1.8:.6f}]   # the triangle, denser\n')
write("double_speed", 'extends = "circle"\nname = "double_speed"\n\n[trajectory]\nperiod = 3.0\nperiods = 4.0\n')
write("circle_r15", 'extends = "circle"\nname = "circle_r15"\n\n[trajectory]\nradius = 1.5\n')
# square4 on the defaults (the built-in sets its own process noise): the test set uses this file
write("square4_default", 'extends = "square4"\nname = "square4_default"\n')
write("hexagon6", 'extends = "hexagon6"\nname = "hexagon6"\n')

# Hold-out teams: not looked at while designing the tuning, flown once at the end.
HOLD = os.path.join(HERE, "holdout")
os.makedirs(HOLD, exist_ok=True)
def hold(name, text):
    with open(os.path.join(HOLD, name + ".toml"), "w") as f:
        f.write(text)

# The off-centre plate: 0.8 × 0.4 m, 0.25 kg uniform plus 0.1 kg at (0.3, 0) from its
# centre; frame at the centre of mass (0.0857, 0), principal axes along the edges.
cx = 0.1 * 0.3 / 0.35
ixx = 0.25 * 0.4**2 / 12
iyy = 0.25 * 0.8**2 / 12 + 0.25 * cx**2 + 0.1 * (0.3 - cx) ** 2
pts = [(-0.4 - cx, 0.2), (0.4 - cx, 0.2), (0.4 - cx, -0.2), (-0.4 - cx, -0.2)]
lines = ['extends = "circle"', 'name = "offcentre4"', "", "[estimation]", 'pose = "kabsch"', "", "[payload]",
         "mass = 0.35", f"inertia = [{ixx:.6f}, {iyy:.6f}, {ixx+iyy:.6f}]", "drag = { linear = 0.0, quadratic = 0.03 }",
         "contact_points = [" + ", ".join(f"[{x:.4f}, {y:.4f}, -0.011]" for x, y in pts) + "]", ""]
for x, y in pts:
    lines += ["[[team.robots]]", f"attach_point = [{x:.4f}, {y:.4f}, 0.011]", "cable_length = 0.5", ""]
hold("offcentre4", "\n".join(lines))
# The paper's payload at 0.45 kg with its inertia unchanged (the mass near the centre): yaw 1.3 Hz.
hold("payload045_compact", 'extends = "circle"\nname = "payload045_compact"\n\n[payload]\nmass = 0.45\n')
# 1 m cables, and unequal cables.
hold("circle_l10", 'extends = "circle"\nname = "circle_l10"\n\n' + circle_robots([1.0] * 3))
hold("circle_unequal", 'extends = "circle"\nname = "circle_unequal"\n\n' + circle_robots([0.4, 0.55, 0.7]))
# A true thin hexagon (J_zz = 5/12 m R², hexagon6.toml has 5/8): yaw 1.09 Hz.
hold("hexagon6_thin", 'extends = "hexagon6"\nname = "hexagon6_thin"\n\n[payload]\ninertia = [0.042188, 0.042188, 0.084375]\n'.replace("0.042188, 0.042188, 0.084375", f"{0.5*0.2025*5/24:.6f}, {0.5*0.2025*5/24:.6f}, {0.5*0.2025*5/12:.6f}"))
# Lissajous with the pentagon.
hold("pentagon5_lissajous", 'extends = "../teams/pentagon5.toml"\nname = "pentagon5_lissajous"\n\n[trajectory]\nkind = "lissajous"\nax = 1.2\nay = 0.8\nperiod = 16.0\nheight = 0.3\nperiods = 1.0\n')
