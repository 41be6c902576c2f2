# A spherical cap (sphere radius 80 mm, 30 mm high, rim 62 mm in radius) on a 10 mm plinth: the route
# crosses the apex along x between the points where the top tilts 35° each way (3-D surface following).
_target_: touchlab.object.dome.Dome
name: dome
sphere_radius_mm: 80.0
cap_height_mm: 30.0
base_height_mm: 10.0
route_tilt_deg: 35.0
compliance: 0.0
