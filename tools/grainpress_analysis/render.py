"""Fig. 2: a packing drawn as depth-sorted discs (an orthographic view of the
spheres, painter's algorithm: far discs first, near ones over them), coloured
by the average excess strain above eps_p, blue (0) to white (0.25, the
paper's scale), darkened with depth so that the grains read in 3D."""
import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize

from .dump import Frame

EXCESS_CMAP = LinearSegmentedColormap.from_list("excess", ["#1d3f9e", "#5b8fd9", "#ffffff"])


def rotation(elev_deg: float, azim_deg: float) -> np.ndarray:
    """Rows: screen x, screen y, towards the viewer (azimuth about z, then elevation)."""
    a, e = np.radians(azim_deg), np.radians(elev_deg)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    # camera looks along -y before rotation: screen x = x, screen y = z, depth = -y
    cam = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    return cam @ rx @ rz


def draw_packing(ax, frame: Frame, elev: float = 20.0, azim: float = -30.0, vmax: float = 0.25,
                 diameter: float = 1.0):
    """Draws the frame's particles on ax (a 2-D axes) and returns a ScalarMappable for a colour bar."""
    c = frame.columns
    xyz = np.column_stack((c["x"], c["y"], c["z"]))
    xyz = xyz - 0.5 * (frame.lo + frame.hi)
    excess = c.get("excess", np.zeros(len(xyz)))
    if "diameter" in c:
        d = c["diameter"]
    elif "radius" in c:
        d = 2 * c["radius"]
    else:
        d = np.full(len(xyz), diameter)
    p = xyz @ rotation(elev, azim).T
    order = np.argsort(p[:, 2])          # far (small depth) first
    p, excess, d = p[order], excess[order], d[order]
    norm = Normalize(0.0, vmax)
    rgb = EXCESS_CMAP(norm(np.clip(excess, 0.0, vmax)))
    depth = p[:, 2]
    span = max(depth.max() - depth.min(), 1e-12) if len(depth) else 1.0
    shade = 0.45 + 0.55 * (depth - depth.min()) / span if len(depth) else depth
    rgb[:, :3] *= shade[:, None]
    coll = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=p[:, :2],
                             offset_transform=ax.transData, facecolors=rgb,
                             edgecolors=(0, 0, 0, 0.35), linewidths=0.15)
    ax.add_collection(coll)
    if len(p):
        pad = d.max()
        ax.set_xlim(p[:, 0].min() - pad, p[:, 0].max() + pad)
        ax.set_ylim(p[:, 1].min() - pad, p[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    from matplotlib.cm import ScalarMappable
    sm = ScalarMappable(norm=norm, cmap=EXCESS_CMAP)
    sm.set_array([])
    return sm
