% A bolted equipment bay (sp scene for issue 19: a cover over bolt heads, with bolts of its own, and a
% counterbored plate). Written by sp.formats.save(sp.generators.bay(), "scenes/bay.sp"); see the
% docstring of sp.generators.bay for the layout. +z is up.
%
% lid lies on box_c with pockets over the heads of box_c_bolt1 and box_c_bolt2 (which hold box_c to
% plate); lid_bolt1 and lid_bolt2 hold the lid, threaded into box_c. bracket_bolt1 and
% bracket_bolt2 sit flush in the counterbores of bracket and thread into plate. A bolt holds the
% parts its shank passes into (sp.heuristics.fastenings), so the lid is held by its own bolts only
% and lifts straight up once they are out; then the box's bolts leave.
%
%   sp plan scenes/bay.sp --planner straight

partlist([plate, box_a, box_b, box_c, lid, bracket, box_a_bolt1, box_a_bolt2, box_b_bolt1, box_b_bolt2, box_c_bolt1, box_c_bolt2, lid_bolt1, lid_bolt2, bracket_bolt1, bracket_bolt2]).
plate(difference(subpart_1, subpart_2)).
subpart_1(difference(subpart_3, subpart_4)).
subpart_3(difference(subpart_5, subpart_6)).
subpart_5(difference(subpart_7, subpart_8)).
subpart_7(difference(subpart_9, subpart_10)).
subpart_9(difference(subpart_11, subpart_12)).
subpart_11(difference(subpart_13, subpart_14)).
subpart_13(difference(subpart_15, subpart_16)).
subpart_15(lexsolid(curve_1, 0.0, 0.0, 1.0)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(0.0, 0.0, 0.0), end(16.0, 0.0, 0.0)).
line_2(start(16.0, 0.0, 0.0), end(16.0, 12.0, 0.0)).
line_3(start(16.0, 12.0, 0.0), end(0.0, 12.0, 0.0)).
line_4(start(0.0, 12.0, 0.0), end(0.0, 0.0, 0.0)).
subpart_16(lexsolid(curve_2, 0.0, 0.0, -0.625)).
curve_2(circarc(center(3.0, 2.5, 1.125), radius(0.25))).
subpart_14(lexsolid(curve_3, 0.0, 0.0, -0.625)).
curve_3(circarc(center(3.0, 5.5, 1.125), radius(0.25))).
subpart_12(lexsolid(curve_4, 0.0, 0.0, -0.625)).
curve_4(circarc(center(8.0, 2.5, 1.125), radius(0.25))).
subpart_10(lexsolid(curve_5, 0.0, 0.0, -0.625)).
curve_5(circarc(center(8.0, 5.5, 1.125), radius(0.25))).
subpart_8(lexsolid(curve_6, 0.0, 0.0, -0.625)).
curve_6(circarc(center(12.0, 2.5, 1.125), radius(0.25))).
subpart_6(lexsolid(curve_7, 0.0, 0.0, -0.625)).
curve_7(circarc(center(12.0, 5.5, 1.125), radius(0.25))).
subpart_4(lexsolid(curve_8, 0.0, 0.0, -0.625)).
curve_8(circarc(center(4.0, 9.5, 1.125), radius(0.25))).
subpart_2(lexsolid(curve_9, 0.0, 0.0, -0.625)).
curve_9(circarc(center(12.0, 9.5, 1.125), radius(0.25))).
box_a(difference(subpart_17, subpart_18)).
subpart_17(difference(subpart_19, subpart_20)).
subpart_19(lexsolid(curve_10, 0.0, 0.0, 3.0)).
curve_10(polygon([line_5, line_6, line_7, line_8])).
line_5(start(1.0, 1.0, 1.0), end(5.0, 1.0, 1.0)).
line_6(start(5.0, 1.0, 1.0), end(5.0, 7.0, 1.0)).
line_7(start(5.0, 7.0, 1.0), end(1.0, 7.0, 1.0)).
line_8(start(1.0, 7.0, 1.0), end(1.0, 1.0, 1.0)).
subpart_20(lexsolid(curve_11, 0.0, 0.0, 3.25)).
curve_11(circarc(center(3.0, 2.5, 0.875), radius(0.25))).
subpart_18(lexsolid(curve_12, 0.0, 0.0, 3.25)).
curve_12(circarc(center(3.0, 5.5, 0.875), radius(0.25))).
box_b(difference(subpart_21, subpart_22)).
subpart_21(difference(subpart_23, subpart_24)).
subpart_23(lexsolid(curve_13, 0.0, 0.0, 2.0)).
curve_13(polygon([line_9, line_10, line_11, line_12])).
line_9(start(6.0, 1.0, 1.0), end(10.0, 1.0, 1.0)).
line_10(start(10.0, 1.0, 1.0), end(10.0, 7.0, 1.0)).
line_11(start(10.0, 7.0, 1.0), end(6.0, 7.0, 1.0)).
line_12(start(6.0, 7.0, 1.0), end(6.0, 1.0, 1.0)).
subpart_24(lexsolid(curve_14, 0.0, 0.0, 2.25)).
curve_14(circarc(center(8.0, 2.5, 0.875), radius(0.25))).
subpart_22(lexsolid(curve_15, 0.0, 0.0, 2.25)).
curve_15(circarc(center(8.0, 5.5, 0.875), radius(0.25))).
box_c(difference(subpart_25, subpart_26)).
subpart_25(difference(subpart_27, subpart_28)).
subpart_27(difference(subpart_29, subpart_30)).
subpart_29(difference(subpart_31, subpart_32)).
subpart_31(lexsolid(curve_16, 0.0, 0.0, 3.0)).
curve_16(polygon([line_13, line_14, line_15, line_16])).
line_13(start(11.0, 1.0, 1.0), end(15.0, 1.0, 1.0)).
line_14(start(15.0, 1.0, 1.0), end(15.0, 7.0, 1.0)).
line_15(start(15.0, 7.0, 1.0), end(11.0, 7.0, 1.0)).
line_16(start(11.0, 7.0, 1.0), end(11.0, 1.0, 1.0)).
subpart_32(lexsolid(curve_17, 0.0, 0.0, 3.25)).
curve_17(circarc(center(12.0, 2.5, 0.875), radius(0.25))).
subpart_30(lexsolid(curve_18, 0.0, 0.0, 3.25)).
curve_18(circarc(center(12.0, 5.5, 0.875), radius(0.25))).
subpart_28(lexsolid(curve_19, 0.0, 0.0, -1.125)).
curve_19(circarc(center(14.0, 2.5, 4.125), radius(0.25))).
subpart_26(lexsolid(curve_20, 0.0, 0.0, -1.125)).
curve_20(circarc(center(14.0, 5.5, 4.125), radius(0.25))).
lid(difference(subpart_33, subpart_34)).
subpart_33(difference(subpart_35, subpart_36)).
subpart_35(difference(subpart_37, subpart_38)).
subpart_37(difference(subpart_39, subpart_40)).
subpart_39(lexsolid(curve_21, 0.0, 0.0, 0.75)).
curve_21(polygon([line_17, line_18, line_19, line_20])).
line_17(start(11.0, 1.0, 4.0), end(15.0, 1.0, 4.0)).
line_18(start(15.0, 1.0, 4.0), end(15.0, 7.0, 4.0)).
line_19(start(15.0, 7.0, 4.0), end(11.0, 7.0, 4.0)).
line_20(start(11.0, 7.0, 4.0), end(11.0, 1.0, 4.0)).
subpart_40(lexsolid(curve_22, 0.0, 0.0, 0.4375)).
curve_22(circarc(center(12.0, 2.5, 3.875), radius(0.4375))).
subpart_38(lexsolid(curve_23, 0.0, 0.0, 0.4375)).
curve_23(circarc(center(12.0, 5.5, 3.875), radius(0.4375))).
subpart_36(lexsolid(curve_24, 0.0, 0.0, 1.0)).
curve_24(circarc(center(14.0, 2.5, 3.875), radius(0.25))).
subpart_34(lexsolid(curve_25, 0.0, 0.0, 1.0)).
curve_25(circarc(center(14.0, 5.5, 3.875), radius(0.25))).
bracket(difference(subpart_41, subpart_42)).
subpart_41(difference(subpart_43, subpart_44)).
subpart_43(difference(subpart_45, subpart_46)).
subpart_45(difference(subpart_47, subpart_48)).
subpart_47(lexsolid(curve_26, 0.0, 0.0, 1.0)).
curve_26(polygon([line_21, line_22, line_23, line_24])).
line_21(start(1.0, 8.0, 1.0), end(15.0, 8.0, 1.0)).
line_22(start(15.0, 8.0, 1.0), end(15.0, 11.0, 1.0)).
line_23(start(15.0, 11.0, 1.0), end(1.0, 11.0, 1.0)).
line_24(start(1.0, 11.0, 1.0), end(1.0, 8.0, 1.0)).
subpart_48(lexsolid(curve_27, 0.0, 0.0, 0.375)).
curve_27(circarc(center(4.0, 9.5, 1.75), radius(0.4375))).
subpart_46(lexsolid(curve_28, 0.0, 0.0, 1.0)).
curve_28(circarc(center(4.0, 9.5, 0.875), radius(0.25))).
subpart_44(lexsolid(curve_29, 0.0, 0.0, 0.375)).
curve_29(circarc(center(12.0, 9.5, 1.75), radius(0.4375))).
subpart_42(lexsolid(curve_30, 0.0, 0.0, 1.0)).
curve_30(circarc(center(12.0, 9.5, 0.875), radius(0.25))).
box_a_bolt1(union(subpart_49, subpart_50), attributes([fastener])).
subpart_49(lexsolid(curve_31, 0.0, 0.0, 0.25)).
curve_31(circarc(center(3.0, 2.5, 4.0), radius(0.375))).
subpart_50(lexsolid(curve_32, -0.0, -0.0, -3.5)).
curve_32(circarc(center(3.0, 2.5, 4.0), radius(0.25))).
box_a_bolt2(union(subpart_51, subpart_52), attributes([fastener])).
subpart_51(lexsolid(curve_33, 0.0, 0.0, 0.25)).
curve_33(circarc(center(3.0, 5.5, 4.0), radius(0.375))).
subpart_52(lexsolid(curve_34, -0.0, -0.0, -3.5)).
curve_34(circarc(center(3.0, 5.5, 4.0), radius(0.25))).
box_b_bolt1(union(subpart_53, subpart_54), attributes([fastener])).
subpart_53(lexsolid(curve_35, 0.0, 0.0, 0.25)).
curve_35(circarc(center(8.0, 2.5, 3.0), radius(0.375))).
subpart_54(lexsolid(curve_36, -0.0, -0.0, -2.5)).
curve_36(circarc(center(8.0, 2.5, 3.0), radius(0.25))).
box_b_bolt2(union(subpart_55, subpart_56), attributes([fastener])).
subpart_55(lexsolid(curve_37, 0.0, 0.0, 0.25)).
curve_37(circarc(center(8.0, 5.5, 3.0), radius(0.375))).
subpart_56(lexsolid(curve_38, -0.0, -0.0, -2.5)).
curve_38(circarc(center(8.0, 5.5, 3.0), radius(0.25))).
box_c_bolt1(union(subpart_57, subpart_58), attributes([fastener])).
subpart_57(lexsolid(curve_39, 0.0, 0.0, 0.25)).
curve_39(circarc(center(12.0, 2.5, 4.0), radius(0.375))).
subpart_58(lexsolid(curve_40, -0.0, -0.0, -3.5)).
curve_40(circarc(center(12.0, 2.5, 4.0), radius(0.25))).
box_c_bolt2(union(subpart_59, subpart_60), attributes([fastener])).
subpart_59(lexsolid(curve_41, 0.0, 0.0, 0.25)).
curve_41(circarc(center(12.0, 5.5, 4.0), radius(0.375))).
subpart_60(lexsolid(curve_42, -0.0, -0.0, -3.5)).
curve_42(circarc(center(12.0, 5.5, 4.0), radius(0.25))).
lid_bolt1(union(subpart_61, subpart_62), attributes([fastener])).
subpart_61(lexsolid(curve_43, 0.0, 0.0, 0.25)).
curve_43(circarc(center(14.0, 2.5, 4.75), radius(0.375))).
subpart_62(lexsolid(curve_44, -0.0, -0.0, -1.75)).
curve_44(circarc(center(14.0, 2.5, 4.75), radius(0.25))).
lid_bolt2(union(subpart_63, subpart_64), attributes([fastener])).
subpart_63(lexsolid(curve_45, 0.0, 0.0, 0.25)).
curve_45(circarc(center(14.0, 5.5, 4.75), radius(0.375))).
subpart_64(lexsolid(curve_46, -0.0, -0.0, -1.75)).
curve_46(circarc(center(14.0, 5.5, 4.75), radius(0.25))).
bracket_bolt1(union(subpart_65, subpart_66), attributes([fastener])).
subpart_65(lexsolid(curve_47, 0.0, 0.0, 0.25)).
curve_47(circarc(center(4.0, 9.5, 1.75), radius(0.375))).
subpart_66(lexsolid(curve_48, -0.0, -0.0, -1.25)).
curve_48(circarc(center(4.0, 9.5, 1.75), radius(0.25))).
bracket_bolt2(union(subpart_67, subpart_68), attributes([fastener])).
subpart_67(lexsolid(curve_49, 0.0, 0.0, 0.25)).
curve_49(circarc(center(12.0, 9.5, 1.75), radius(0.375))).
subpart_68(lexsolid(curve_50, -0.0, -0.0, -1.25)).
curve_50(circarc(center(12.0, 9.5, 1.75), radius(0.25))).
