// primo::arm: the URDF reader and the scene reader — the shipped files, and a
// precise error (file, line, element) for every kind of bad input.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include "test_util.hpp"

#include "arm/model.hpp"
#include "arm/scene.hpp"

#include <cmath>
#include <string>
#include <vector>

using namespace primo::arm;

namespace {

const char *kUrdf = "plant/robot/rx60.urdf";
const char *kScene = "plant/scene/table.scene";

/// parse must throw ParseError whose message holds every one of `parts`.
template <typename F> void expect_error(F parse, const std::vector<std::string> &parts)
{
	try {
		parse();
	} catch (const ParseError &e) {
		const std::string msg = e.what();
		for (const std::string &p : parts) {
			if (msg.find(p) == std::string::npos) {
				print_error("error message \"%s\" lacks \"%s\"\n", msg.c_str(), p.c_str());
				fail();
			}
		}
		return;
	}
	print_error("no ParseError (expected one with \"%s\")\n", parts.empty() ? "" : parts[0].c_str());
	fail();
}

void urdf_error(const std::string &xml, const std::vector<std::string> &parts)
{
	expect_error([&] { parse_urdf_string(xml, "t.urdf"); }, parts);
}

std::string at_line(const std::string &text, const std::string &what)
{
	return "t.urdf:" + std::to_string(line_of(text, what)) + ":";
}

void test_rx60_parses(void **)
{
	const Model m = parse_urdf_file(src_path(kUrdf));
	assert_string_equal(m.name.c_str(), "rx60");
	assert_int_equal(m.links.size(), 9);
	assert_int_equal(m.joints.size(), 8);
	assert_string_equal(m.links[static_cast<size_t>(m.root)].name.c_str(), "base_link");
	const std::vector<int> chain = m.chain_to("tool_tcp");
	assert_int_equal(chain.size(), 8);
	int actuated = 0;
	for (int j : chain)
		actuated += m.joints[static_cast<size_t>(j)].actuated();
	assert_int_equal(actuated, 6);
	const Joint &j5 = m.joints[static_cast<size_t>(m.joint_index("joint5"))];
	assert_true(j5.type == JointType::revolute);
	assert_true(std::abs(j5.lower - -1.9111) < 1e-12 && std::abs(j5.upper - 2.1031) < 1e-12);
	assert_true(std::abs(j5.effort - 25) < 1e-12 && std::abs(j5.velocity - 5.585) < 1e-12);
	assert_true(std::abs(j5.damping - 0.4) < 1e-12 && std::abs(j5.friction - 0.8) < 1e-12);
	assert_true(j5.axis[1] == 1.0);
	const Joint &j3 = m.joints[static_cast<size_t>(m.joint_index("joint3"))];
	assert_true(j3.origin.xyz[1] == 0.049 && j3.origin.xyz[2] == 0.290);
	double mass = 0;
	for (const Link &l : m.links)
		mass += l.mass_kg;
	assert_true(std::abs(mass - 41.0) < 1e-9);
	const Link &tool = m.links[static_cast<size_t>(m.link_index("tool"))];
	assert_int_equal(tool.collisions.size(), 1);
	assert_true(tool.collisions[0].shape == Collision::Shape::sphere);
	assert_true(tool.collisions[0].size[0] == 0.01);
	assert_false(m.links[static_cast<size_t>(m.link_index("tool_tcp"))].has_inertial);
	assert_true(m.joints[static_cast<size_t>(m.joint_index("tool_joint"))].type == JointType::fixed);
}

void test_urdf_malformed_xml(void **)
{
	const std::string x = read_text(kUrdf);
	const std::string bad = replaced(x, "<link name=\"link3\">", "<link name=\"link3\"");
	urdf_error(bad, {"t.urdf:", "malformed XML"});
	urdf_error("", {"malformed XML"});
	urdf_error("<robt name=\"x\"/>", {"t.urdf:1:", "root element must be <robot>"});
	urdf_error("<robot/>", {"t.urdf:1:", "<robot>", "missing attribute 'name'"});
	urdf_error("<robot name=\"x\"/>", {"no <link>"});
}

void test_urdf_missing_inertial(void **)
{
	const std::string x = read_text(kUrdf);
	const size_t a = x.find("<link name=\"link3\">");
	const size_t b = x.find("<inertial>", a), e = x.find("</inertial>", a) + 11;
	std::string bad = x;
	bad.erase(b, e - b);
	urdf_error(bad, {at_line(bad, "<link name=\"link3\">"), "<link name=\"link3\">", "missing <inertial>",
			 "revolute joint 'joint3'"});
	// a massless frame on a fixed joint is fine (tool_tcp is one)
	parse_urdf_string(x, "t.urdf");
	// missing mass / inertia inside <inertial>
	bad = replaced(x, "<mass value=\"5\"/>", "");
	urdf_error(bad, {"<inertial>: missing <mass>"});
	bad = replaced(x, "<inertia ixx=\"0.02117\"", "<inertia");
	urdf_error(bad, {at_line(bad, "<inertia iyy=\"0.02117\""), "<inertia>", "missing attribute 'ixx'"});
}

void test_urdf_unknown_joint_type(void **)
{
	const std::string x = read_text(kUrdf);
	const std::string bad = replaced(x, "<joint name=\"joint4\" type=\"revolute\">",
					 "<joint name=\"joint4\" type=\"hinge\">");
	urdf_error(bad, {at_line(bad, "type=\"hinge\""), "<joint name=\"joint4\">", "unknown joint type 'hinge'"});
	urdf_error(replaced(x, "<joint name=\"joint4\" type=\"revolute\">", "<joint name=\"joint4\">"),
		   {"<joint name=\"joint4\">", "missing attribute 'type'"});
}

void test_urdf_cycle(void **)
{
	// joint1 (base -> link1) turned into link5 -> base_link: the chain closes on itself
	const std::string x = read_text(kUrdf);
	std::string bad = replaced(x, "<parent link=\"base_link\"/>\n    <child link=\"link1\"/>",
				   "<parent link=\"link5\"/>\n    <child link=\"base_link\"/>");
	bad = replaced(bad, "<parent link=\"link5\"/>\n    <child link=\"flange\"/>",
		       "<parent link=\"link5\"/>\n    <child link=\"link1\"/>");
	bad = replaced(bad, "<parent link=\"flange\"/>", "<parent link=\"link1\"/>");
	urdf_error(bad, {"kinematic cycle"});
	// a link with two parents
	bad = replaced(x, "<parent link=\"link4\"/>\n    <child link=\"link5\"/>",
		       "<parent link=\"link4\"/>\n    <child link=\"link3\"/>");
	urdf_error(bad, {"<joint name=\"joint5\">", "link 'link3' already has a parent (joint 'joint3')"});
	// two roots
	bad = replaced(x, "<child link=\"link1\"/>", "<child link=\"link2\"/>");
	urdf_error(bad, {"already has a parent"});
	bad = replaced(x, "<link name=\"tool_tcp\"/>", "<link name=\"tool_tcp\"/><link name=\"stray\"/>");
	urdf_error(bad, {"two root links 'base_link' and 'stray'"});
	// unknown link, self loop
	bad = replaced(x, "<child link=\"link2\"/>", "<child link=\"link7\"/>");
	urdf_error(bad, {at_line(bad, "<child link=\"link7\"/>"), "<child>", "unknown link 'link7'"});
	bad = replaced(x, "<child link=\"link2\"/>", "<child link=\"link1\"/>");
	urdf_error(bad, {"parent and child are the same link 'link1'"});
}

void test_urdf_bad_numbers(void **)
{
	const std::string x = read_text(kUrdf);
	std::string bad = replaced(x, "<mass value=\"8\"/>", "<mass value=\"0\"/>");
	urdf_error(bad, {at_line(bad, "<mass value=\"0\"/>"), "<mass>", "mass must be > 0"});
	urdf_error(replaced(x, "<mass value=\"8\"/>", "<mass value=\"-2\"/>"), {"mass must be > 0"});
	bad = replaced(x, "<mass value=\"8\"/>", "<mass value=\"nan\"/>");
	urdf_error(bad, {at_line(bad, "\"nan\""), "attribute 'value' = \"nan\": not a finite number"});
	bad = replaced(x, "<origin xyz=\"0 0.049 0.290\"", "<origin xyz=\"0 NaN 0.290\"");
	urdf_error(bad, {at_line(bad, "NaN"), "<origin>", "not a finite number"});
	urdf_error(replaced(x, "<origin xyz=\"0 0.049 0.290\"", "<origin xyz=\"0 1e999 0.290\""),
		   {"not a finite number"});
	urdf_error(replaced(x, "<origin xyz=\"0 0.049 0.290\"", "<origin xyz=\"0 0.049\""),
		   {"expected 3 numbers"});
	urdf_error(replaced(x, "<origin xyz=\"0 0.049 0.290\"", "<origin xyz=\"0 0.049 0.290 1\""),
		   {"expected 3 numbers, found more"});
	urdf_error(replaced(x, "<origin xyz=\"0 0.049 0.290\"", "<origin xyz=\"0 0.049 0.29x\""),
		   {"found more"});
	urdf_error(replaced(x, "ixx=\"0.02117\"", "ixx=\"-0.02117\""), {"not positive definite"});
	urdf_error(replaced(x, "izz=\"0.009\"", "izz=\"0.5\""), {"triangle inequality"});
	urdf_error(replaced(x, "lower=\"-2.3475\" upper=\"2.3475\"", "lower=\"2.3475\" upper=\"-2.3475\""),
		   {"<limit>", "lower > upper"});
	urdf_error(replaced(x, "effort=\"80\"", "effort=\"0\""), {"effort must be > 0"});
	urdf_error(replaced(x, "<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>"), {"<axis>", "axis must not be zero"});
	urdf_error(replaced(x, "damping=\"1.5\"", "damping=\"-1\""), {"<dynamics>", "damping must be >= 0"});
	urdf_error(replaced(x, "friction=\"2.0\"", "friction=\"inf\""), {"not a finite number"});
	// a revolute joint needs <limit>
	bad = replaced(x, "<limit lower=\"-2.3475\" upper=\"2.3475\" effort=\"80\" velocity=\"5.568\"/>", "");
	urdf_error(bad, {"<joint name=\"joint3\">", "missing <limit>"});
	urdf_error(replaced(x, "<sphere radius=\"0.01\"/>", "<sphere radius=\"0\"/>"), {"size must be > 0"});
	urdf_error(replaced(x, "<sphere radius=\"0.01\"/>", "<mesh filename=\"x.stl\"/>"),
		   {"<mesh>", "unsupported collision geometry"});
	urdf_error(replaced(x, "<link name=\"link4\">", "<link name=\"link3\">"), {"duplicate link name 'link3'"});
	expect_error([] { parse_urdf_file("/nonexistent/x.urdf"); }, {"/nonexistent/x.urdf: cannot open"});
}

void scene_error(const std::string &text, const std::vector<std::string> &parts)
{
	expect_error([&] { parse_scene_string(text, "t.scene"); }, parts);
}

void test_scene_default(void **)
{
	const Scene s = parse_scene_file(src_path(kScene));
	assert_true(s.gravity[2] == -9.81);
	assert_int_equal(s.boxes.size(), 4);
	assert_int_equal(s.max_contacts, 4);
	const SceneBox &t = s.boxes[static_cast<size_t>(s.box_index("top"))];
	assert_true(t.is_static);
	assert_true(t.size[0] == 0.40 && t.size[2] == 0.05 && t.pose.xyz[2] == 0.075);
	assert_true(t.contact.mu == 0.6 && t.contact.stiffness_n_m == 1e6 && t.contact.damping_n_s_m == 2000);
	const SceneBox &b = s.boxes[static_cast<size_t>(s.box_index("block"))];
	assert_false(b.is_static);
	assert_true(b.mass_kg == 0.4 && b.contact.mu == 0.5);
	assert_true(b.contact.stiffness_n_m == 2e5); // from the contact defaults
	assert_int_equal(s.box_index("nothing"), -1);
	// the conveyor of the session-4 contract: belt top z = 0.13 along -x at
	// y = -0.30, the 50 x 50 x 30 mm piece from (0.50, -0.30, 0.145), 0.25 m
	const SceneConveyor &cv = s.conveyor;
	assert_true(cv.present);
	assert_int_equal(cv.belt, s.box_index("belt"));
	assert_int_equal(cv.piece, s.box_index("part"));
	const SceneBox &belt = s.boxes[static_cast<size_t>(cv.belt)];
	const SceneBox &part = s.boxes[static_cast<size_t>(cv.piece)];
	assert_true(belt.is_static && !belt.kinematic);
	assert_true(std::fabs(belt.pose.xyz[2] + 0.5 * belt.size[2] - 0.13) < 1e-12);
	assert_true(std::fabs(belt.size[1] - 0.10) < 1e-12 && std::fabs(belt.pose.xyz[1] + 0.30) < 1e-12);
	assert_true(std::fabs(belt.pose.xyz[2] - 0.5 * belt.size[2] - 0.10) < 1e-12);  // on the table top
	assert_true(!part.is_static && part.kinematic);
	assert_true(part.size[0] == 0.05 && part.size[1] == 0.05 && part.size[2] == 0.03);
	assert_true(part.pose.xyz[0] == 0.50 && part.pose.xyz[1] == -0.30 && std::fabs(part.pose.xyz[2] - 0.145) < 1e-12);
	assert_true(cv.dir[0] == -1 && cv.dir[1] == 0 && cv.dir[2] == 0);
	assert_true(cv.travel_m == 0.25 && cv.speed_m_s == 0.02 && cv.ramp_s == 0.5);
	// the belt carries the piece over its whole travel
	const double end_x = part.pose.xyz[0] - cv.travel_m;
	assert_true(belt.pose.xyz[0] - 0.5 * belt.size[0] <= end_x - 0.5 * part.size[0]);
	assert_true(belt.pose.xyz[0] + 0.5 * belt.size[0] >= part.pose.xyz[0] + 0.5 * part.size[0]);
}

void test_scene_conveyor_errors(void **)
{
	const std::string piece = "workpiece p size 0.05 0.05 0.03 pos 0.5 0 0.1 kinematic\n";
	const Scene ok = parse_scene_string(piece + "conveyor c size 0.4 0.1 0.03 pos 0.4 0 0.07 carries p dir 0 2 0 "
						    "travel 0.2\n", "t.scene");
	assert_true(ok.conveyor.present && ok.conveyor.dir[1] == 1.0);  // normalised
	assert_true(ok.conveyor.speed_m_s == 0.02 && ok.conveyor.ramp_s == 0.5); // defaults
	const std::string belt = "conveyor c size 0.4 0.1 0.03 pos 0.4 0 0.07 ";
	scene_error(belt + "dir 1 0 0 travel 0.2\n", {"t.scene:1: conveyor 'c': missing required key 'carries'"});
	scene_error(belt + "carries p dir 1 0 0 travel 0.2\n", {"carries 'p': no such workpiece before this line"});
	scene_error("workpiece p size 0.05 0.05 0.03 pos 0.5 0 0.1 mass 1\n" + belt + "carries p dir 1 0 0 travel 1\n",
		    {"t.scene:2: conveyor 'c': carries 'p': not a kinematic workpiece"});
	scene_error(piece + belt + "carries p travel 0.2\n", {"missing required key 'dir'"});
	scene_error(piece + belt + "carries p dir 1 0 0\n", {"missing required key 'travel'"});
	scene_error(piece + belt + "carries p dir 0 0 0 travel 0.2\n", {"dir must not be zero"});
	scene_error(piece + belt + "carries p dir 1 0 0 travel -1\n", {"travel must be > 0"});
	scene_error(piece + belt + "carries p dir 1 0 0 travel 1 speed 0\n", {"speed must be > 0"});
	scene_error(piece + belt + "carries p dir 1 0 0 travel 1 ramp -0.1\n", {"ramp must be 0..60 s"});
	scene_error(piece + belt + "carries p dir 1 0 0 travel 1 mass 2\n", {"unknown key 'mass' (size, pos, rpy, carries"});
	scene_error(piece + belt + "carries p dir 1 0 0 travel 1\nconveyor d size 1 1 1 pos 0 0 0 carries p dir 1 0 0 travel 1\n",
		    {"t.scene:3: conveyor 'd': a second conveyor (first on line 2): at most one"});
	scene_error("workpiece p size 0.05 0.05 0.03 pos 0.5 0 0.1\n", {"missing required key 'mass' (or 'kinematic')"});
	scene_error("workpiece p size 0.05 0.05 0.03 pos 0.5 0 0.1 kinematic mass 1\n", {"a kinematic workpiece has no mass"});
	scene_error("table t size 1 1 1 pos 0 0 0 kinematic\n", {"unknown key 'kinematic'"});
}

void test_scene_errors(void **)
{
	const std::string ok = "table t size 1 1 0.1 pos 0 0 0\n";
	parse_scene_string(ok, "t.scene");
	parse_scene_string("# only a comment\n\n   \n", "t.scene");
	scene_error("gravity 0 0\n", {"t.scene:1: gravity: key 'gravity' needs 3 numbers, got 2"});
	scene_error("\n\ngravity 0 0 -9.81 1\n", {"t.scene:3: gravity: expected 3 numbers, found more"});
	scene_error("gravity 0 0 -9.81\ngravity 0 0 -9.81\n", {"t.scene:2: gravity: given twice"});
	scene_error("gravity 0 0 -1e300\n", {"t.scene:1: gravity: |gravity| must be at most 100 m/s^2"});
	scene_error("tabel t size 1 1 1 pos 0 0 0\n", {"t.scene:1: unknown statement 'tabel'"});
	scene_error("table\n", {"t.scene:1: table: missing NAME"});
	scene_error("table t size 1 1 pos 0 0 0\n", {"t.scene:1: table 't': key 'size': \"pos\" is not a number"});
	scene_error("table t size 1 1\n", {"t.scene:1: table 't': key 'size' needs 3 numbers, got 2"});
	scene_error("table t pos 0 0 0\n", {"table 't': missing required key 'size'"});
	scene_error("table t size 1 1 1\n", {"table 't': missing required key 'pos'"});
	scene_error("table t size 1 0 1 pos 0 0 0\n", {"size must be > 0"});
	scene_error("table t size 1 1 1 pos 0 nan 0\n", {"key 'pos': \"nan\" is not a finite number"});
	scene_error("table t size 1 1 1 pos 0 0 0 colour red\n", {"unknown key 'colour'"});
	scene_error("table t size 1 1 1 pos 0 0 0 mass 1\n", {"unknown key 'mass'"});
	scene_error("table t size 1 1 1 pos 0 0 0 mu -1\n", {"mu must be >= 0"});
	scene_error("table t size 1 1 1 pos 0 0 0 stiffness 0\n", {"stiffness must be > 0"});
	scene_error("table t size 1 1 1 pos 0 0 0 damping -3\n", {"damping must be >= 0"});
	scene_error(ok + "table t size 1 1 1 pos 0 0 0\n", {"t.scene:2: table 't': duplicate name (first on line 1)"});
	scene_error("workpiece w size 1 1 1 pos 0 0 0\n", {"workpiece 'w': missing required key 'mass'"});
	scene_error("workpiece w size 1 1 1 pos 0 0 0 mass 0\n", {"workpiece 'w': mass must be > 0"});
	scene_error(ok + "contact mu 1\n", {"t.scene:2: contact: must come before the first table"});
	scene_error("contact max 0\n", {"max must be an integer 1..16"});
	scene_error("contact max 2.5\n", {"max must be an integer"});
	scene_error("contact spring 3\n", {"unknown key 'spring'"});
	scene_error("robot pos 0 0\n", {"robot: key 'pos' needs 3 numbers, got 2"});
	scene_error("robot at 0 0 0\n", {"robot: unknown key 'at'"});
	std::string many;
	for (int i = 0; i <= kSceneMaxBoxesPerKind; i++)
		many += "table t" + std::to_string(i) + " size 1 1 1 pos 0 0 0\n";
	scene_error(many, {"more than 16 tables"});
	expect_error([] { parse_scene_file("/nonexistent.scene"); }, {"/nonexistent.scene: cannot open"});
}

} // namespace

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_rx60_parses),
		cmocka_unit_test(test_urdf_malformed_xml),
		cmocka_unit_test(test_urdf_missing_inertial),
		cmocka_unit_test(test_urdf_unknown_joint_type),
		cmocka_unit_test(test_urdf_cycle),
		cmocka_unit_test(test_urdf_bad_numbers),
		cmocka_unit_test(test_scene_default),
		cmocka_unit_test(test_scene_errors),
		cmocka_unit_test(test_scene_conveyor_errors),
	};
	return cmocka_run_group_tests(tests, nullptr, nullptr);
}
