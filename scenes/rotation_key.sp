% A key in a keyhole: a removal that needs a rotation (sp scene for issue 5).
%
% base_1 is a block 10 x 6 x 10 (x, y, z) with a closed chamber inside (x 2..8, y 1..4, z 2..8) and
% a slot through its top wall into the chamber (x 2.125..7.875, y 4..6, z 4.25..5.75: long along x).
% key_1 is a T: a stem 0.75 x 0.75 (x 4.625..5.375, z 4.625..5.375) from the chamber floor (y = 1)
% up through the slot to y = 8, and a crossbar 0.75 x 1 x 5 across it on the chamber floor (y 1..2,
% z 2.5..7.5), long along z, across the slot. Sliding frees nothing: the crossbar cannot pass the
% slot until the key has turned by 90 degrees about its stem (the chamber leaves room for it to
% turn: a circle of radius 3 about the stem), after which it leaves along +y. Straight and
% axis-path moves fail; the OMPL planners in SE(3) find the turn, and so does the hinge planner
% (a turn about the stem while sliding along it, found by a grid search).
%
%   sp plan scenes/rotation_key.sp --planner straight,axis-path,rrtconnect
%   sp plan scenes/rotation_key.sp --planner straight,hinge

partlist([key_1, base_1]).
units(cm).
key_1(union(subpart_1, subpart_2)).
subpart_1(lexsolid(curve_1, 0.0, 0.0, 0.75)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(4.625, 1.0, 4.625), end(5.375, 1.0, 4.625)).
line_2(start(5.375, 1.0, 4.625), end(5.375, 8.0, 4.625)).
line_3(start(5.375, 8.0, 4.625), end(4.625, 8.0, 4.625)).
line_4(start(4.625, 8.0, 4.625), end(4.625, 1.0, 4.625)).
subpart_2(lexsolid(curve_2, 0.0, 0.0, 5.0)).
curve_2(polygon([line_5, line_6, line_7, line_8])).
line_5(start(4.625, 1.0, 2.5), end(5.375, 1.0, 2.5)).
line_6(start(5.375, 1.0, 2.5), end(5.375, 2.0, 2.5)).
line_7(start(5.375, 2.0, 2.5), end(4.625, 2.0, 2.5)).
line_8(start(4.625, 2.0, 2.5), end(4.625, 1.0, 2.5)).
base_1(difference(subpart_3, subpart_4)).
subpart_3(difference(subpart_5, subpart_6)).
subpart_5(lexsolid(curve_3, 0.0, 0.0, 10.0)).
curve_3(polygon([line_9, line_10, line_11, line_12])).
line_9(start(0.0, 0.0, 0.0), end(10.0, 0.0, 0.0)).
line_10(start(10.0, 0.0, 0.0), end(10.0, 6.0, 0.0)).
line_11(start(10.0, 6.0, 0.0), end(0.0, 6.0, 0.0)).
line_12(start(0.0, 6.0, 0.0), end(0.0, 0.0, 0.0)).
subpart_6(lexsolid(curve_4, 0.0, 0.0, 6.0)).
curve_4(polygon([line_13, line_14, line_15, line_16])).
line_13(start(2.0, 1.0, 2.0), end(8.0, 1.0, 2.0)).
line_14(start(8.0, 1.0, 2.0), end(8.0, 4.0, 2.0)).
line_15(start(8.0, 4.0, 2.0), end(2.0, 4.0, 2.0)).
line_16(start(2.0, 4.0, 2.0), end(2.0, 1.0, 2.0)).
subpart_4(lexsolid(curve_5, 0.0, 0.0, 1.5)).
curve_5(polygon([line_17, line_18, line_19, line_20])).
line_17(start(2.125, 3.5, 4.25), end(7.875, 3.5, 4.25)).
line_18(start(7.875, 3.5, 4.25), end(7.875, 6.5, 4.25)).
line_19(start(7.875, 6.5, 4.25), end(2.125, 6.5, 4.25)).
line_20(start(2.125, 6.5, 4.25), end(2.125, 3.5, 4.25)).
