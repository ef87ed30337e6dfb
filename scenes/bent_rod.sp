% A ring threaded on a bent rod: a removal along a curve (sp scene for issue 5).
%
% rod_1 is one fixed part: a base plate (x, y -2..2, z -1..0), a rod of radius 0.25 up the z axis
% from the plate to z = 4, a quarter-turn elbow of bend radius 1 about the line through (1, 0, 4)
% along y, and a straight end along +x from x = 1 to x = 3 at z = 5. ring_1 is a ring of bore
% radius 0.28 and outer radius 0.6, 0.4 high (z 1..1.4), on the rod. Only the bent way is open:
% up the rod, round the elbow (the ring's axis turning with the rod), off the end along +x. The
% clearance (0.03) is one and a half times the sagitta of the ring's bore on the elbow (0.02), so
% that the way out is a thin tube in SE(3). The `follow` planner traces the rod's centreline and
% rides the ring along it; straight and axis-path moves fail.
%
%   sp plan scenes/bent_rod.sp --planner straight,axis-path,follow

partlist([ring_1, rod_1]).
units(cm).
ring_1(revsolid(line(start(0.0, 0.0, 0.0), end(0.0, 0.0, 1.0)), curve_1, 0.0, 0.0)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(0.28, 0.0, 1.0), end(0.6, 0.0, 1.0)).
line_2(start(0.6, 0.0, 1.0), end(0.6, 0.0, 1.4)).
line_3(start(0.6, 0.0, 1.4), end(0.28, 0.0, 1.4)).
line_4(start(0.28, 0.0, 1.4), end(0.28, 0.0, 1.0)).
rod_1(union(subpart_1, subpart_2)).
subpart_1(union(subpart_3, subpart_4)).
subpart_3(lexsolid(curve_2, 0.0, 0.0, 1.0)).
curve_2(polygon([line_5, line_6, line_7, line_8])).
line_5(start(-2.0, -2.0, -1.0), end(2.0, -2.0, -1.0)).
line_6(start(2.0, -2.0, -1.0), end(2.0, 2.0, -1.0)).
line_7(start(2.0, 2.0, -1.0), end(-2.0, 2.0, -1.0)).
line_8(start(-2.0, 2.0, -1.0), end(-2.0, -2.0, -1.0)).
subpart_4(lexsolid(circarc(center(0.0, 0.0, -0.5), radius(0.25), normal(0.0, 0.0, 1.0)), 0.0, 0.0, 4.5)).
subpart_2(union(subpart_5, subpart_6)).
subpart_5(revsolid(line(start(1.0, 0.0, 4.0), end(1.0, 1.0, 4.0)), circarc(center(0.0, 0.0, 4.0), radius(0.25), normal(0.0, 0.0, 1.0)), 0.0, 1.5707963267948966)).
subpart_6(lexsolid(circarc(center(1.0, 0.0, 5.0), radius(0.25), normal(1.0, 0.0, 0.0)), 2.0, 0.0, 0.0)).
