% An L-shaped slot (sp scene for issue 5: multi-segment removals).
%
% base_1 is a block 10 x 10 x 4 (x, y, z) with a closed L-shaped tunnel in its middle layer
% (z 1..3): a horizontal leg along x (x 1..9, y 1..3) and a vertical leg along y (x 1..3,
% y 1..10) that opens on the top face y = 10. peg_1 (1.75 x 1.75 x 1.75) rests on the floor of the
% horizontal leg at its far end (x 7.125..8.875, y 1..2.75). No straight move frees either part; the peg
% leaves by sliding along -x until it touches the end of the leg (x = 1), then along +y out of the
% top: two segments, found by the axis-path planner (slide until contact, turn, slide) and by OMPL.
%
%   sp plan scenes/l_slot.sp --planner straight,axis-path
%   sp plan scenes/l_slot.sp --planner rrtconnect

partlist([peg_1, base_1]).
units(cm).
peg_1(lexsolid(curve_1, 0.0, 0.0, 1.75)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(7.125, 1.0, 1.125), end(8.875, 1.0, 1.125)).
line_2(start(8.875, 1.0, 1.125), end(8.875, 2.75, 1.125)).
line_3(start(8.875, 2.75, 1.125), end(7.125, 2.75, 1.125)).
line_4(start(7.125, 2.75, 1.125), end(7.125, 1.0, 1.125)).
base_1(difference(subpart_1, subpart_2)).
subpart_1(difference(subpart_3, subpart_4)).
subpart_3(lexsolid(curve_2, 0.0, 0.0, 4.0)).
curve_2(polygon([line_5, line_6, line_7, line_8])).
line_5(start(0.0, 0.0, 0.0), end(10.0, 0.0, 0.0)).
line_6(start(10.0, 0.0, 0.0), end(10.0, 10.0, 0.0)).
line_7(start(10.0, 10.0, 0.0), end(0.0, 10.0, 0.0)).
line_8(start(0.0, 10.0, 0.0), end(0.0, 0.0, 0.0)).
subpart_4(lexsolid(curve_3, 0.0, 0.0, 2.0)).
curve_3(polygon([line_9, line_10, line_11, line_12])).
line_9(start(1.0, 1.0, 1.0), end(9.0, 1.0, 1.0)).
line_10(start(9.0, 1.0, 1.0), end(9.0, 3.0, 1.0)).
line_11(start(9.0, 3.0, 1.0), end(1.0, 3.0, 1.0)).
line_12(start(1.0, 3.0, 1.0), end(1.0, 1.0, 1.0)).
subpart_2(lexsolid(curve_4, 0.0, 0.0, 2.0)).
curve_4(polygon([line_13, line_14, line_15, line_16])).
line_13(start(1.0, 1.0, 1.0), end(3.0, 1.0, 1.0)).
line_14(start(3.0, 1.0, 1.0), end(3.0, 10.5, 1.0)).
line_15(start(3.0, 10.5, 1.0), end(1.0, 10.5, 1.0)).
line_16(start(1.0, 10.5, 1.0), end(1.0, 1.0, 1.0)).
