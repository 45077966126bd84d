#include "arm/scene.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace primo::arm {

int Scene::box_index(const std::string &n) const
{
	for (size_t i = 0; i < boxes.size(); i++)
		if (boxes[i].name == n)
			return static_cast<int>(i);
	return -1;
}

namespace {

struct LineReader {
	const std::string &src;
	int line;
	std::string what; ///< "table 'top'" once known
	std::vector<std::string> tok;
	size_t at = 1;

	[[noreturn]] void fail(const std::string &msg) const
	{
		std::ostringstream s;
		s << src << ":" << line << ": " << (what.empty() ? "" : what + ": ") << msg;
		throw ParseError(s.str());
	}

	bool more() const { return at < tok.size(); }

	double number(const std::string &key)
	{
		if (!more())
			fail("key '" + key + "' needs more numbers (line ends)");
		const std::string &t = tok[at];
		char *end = nullptr;
		errno = 0;
		const double v = std::strtod(t.c_str(), &end);
		if (end == t.c_str() || *end != '\0')
			fail("key '" + key + "': \"" + t + "\" is not a number");
		if (!std::isfinite(v) || errno == ERANGE)
			fail("key '" + key + "': \"" + t + "\" is not a finite number");
		at++;
		return v;
	}

	void numbers(const std::string &key, double *out, int n)
	{
		for (int i = 0; i < n; i++) {
			if (!more())
				fail("key '" + key + "' needs " + std::to_string(n) + " numbers, got " +
				     std::to_string(i));
			out[i] = number(key);
		}
	}

	/// key = tok[at++]; a contact key (mu, stiffness, damping) into c.
	bool contact_key(const std::string &key, ContactParams &c)
	{
		if (key == "mu") {
			c.mu = number(key);
			if (c.mu < 0)
				fail("mu must be >= 0");
		} else if (key == "stiffness") {
			c.stiffness_n_m = number(key);
			if (!(c.stiffness_n_m > 0))
				fail("stiffness must be > 0");
		} else if (key == "damping") {
			c.damping_n_s_m = number(key);
			if (c.damping_n_s_m < 0)
				fail("damping must be >= 0");
		} else {
			return false;
		}
		return true;
	}
};

std::vector<std::string> split(const std::string &l)
{
	std::vector<std::string> t;
	std::istringstream s(l);
	std::string w;
	while (s >> w)
		t.push_back(w);
	return t;
}

} // namespace

Scene parse_scene_string(const std::string &text, const std::string &src)
{
	Scene sc;
	std::istringstream in(text);
	std::string raw;
	int lineno = 0;
	bool seen_gravity = false, seen_robot = false, seen_contact = false;
	int n_static = 0, n_free = 0;
	while (std::getline(in, raw)) {
		lineno++;
		const size_t hash = raw.find('#');
		if (hash != std::string::npos)
			raw.erase(hash);
		LineReader r{src, lineno, "", split(raw)};
		if (r.tok.empty())
			continue;
		const std::string kw = r.tok[0];
		if (kw == "gravity") {
			r.what = "gravity";
			if (seen_gravity)
				r.fail("given twice");
			seen_gravity = true;
			r.numbers("gravity", sc.gravity.data(), 3);
			if (r.more())
				r.fail("expected 3 numbers, found more");
			if (std::sqrt(sc.gravity[0] * sc.gravity[0] + sc.gravity[1] * sc.gravity[1] +
				      sc.gravity[2] * sc.gravity[2]) > 100)
				r.fail("|gravity| must be at most 100 m/s^2");
		} else if (kw == "robot") {
			r.what = "robot";
			if (seen_robot)
				r.fail("given twice");
			seen_robot = true;
			while (r.more()) {
				const std::string key = r.tok[r.at++];
				if (key == "pos")
					r.numbers(key, sc.robot.xyz.data(), 3);
				else if (key == "rpy")
					r.numbers(key, sc.robot.rpy.data(), 3);
				else
					r.fail("unknown key '" + key + "' (pos, rpy)");
			}
		} else if (kw == "contact") {
			r.what = "contact";
			if (seen_contact)
				r.fail("given twice");
			if (!sc.boxes.empty())
				r.fail("must come before the first table or workpiece");
			seen_contact = true;
			while (r.more()) {
				const std::string key = r.tok[r.at++];
				if (key == "max") {
					const double v = r.number(key);
					if (!(v >= 1 && v <= kSceneMaxContacts) || v != std::floor(v))
						r.fail("max must be an integer 1.." + std::to_string(kSceneMaxContacts));
					sc.max_contacts = static_cast<int>(v);
				} else if (!r.contact_key(key, sc.contact)) {
					r.fail("unknown key '" + key + "' (mu, stiffness, damping, max)");
				}
			}
		} else if (kw == "table" || kw == "workpiece" || kw == "conveyor") {
			SceneBox b;
			const bool is_conv = kw == "conveyor";
			SceneConveyor cv;
			bool has_carries = false, has_dir = false, has_travel = false;
			b.is_static = kw != "workpiece";
			b.line = lineno;
			b.contact = sc.contact;
			r.what = kw;
			if (r.tok.size() < 2)
				r.fail("missing NAME");
			b.name = r.tok[1];
			r.what = kw + " '" + b.name + "'";
			r.at = 2;
			if (sc.box_index(b.name) >= 0)
				r.fail("duplicate name (first on line " +
				       std::to_string(sc.boxes[static_cast<size_t>(sc.box_index(b.name))].line) + ")");
			if ((b.is_static ? ++n_static : ++n_free) > kSceneMaxBoxesPerKind)
				r.fail("more than " + std::to_string(kSceneMaxBoxesPerKind) + " " +
				       (b.is_static ? "tables and conveyors" : "workpieces"));
			bool has_size = false, has_pos = false, has_mass = false;
			while (r.more()) {
				const std::string key = r.tok[r.at++];
				if (key == "size") {
					r.numbers(key, b.size.data(), 3);
					for (double v : b.size)
						if (!(v > 0))
							r.fail("size must be > 0 in every axis");
					has_size = true;
				} else if (key == "pos") {
					r.numbers(key, b.pose.xyz.data(), 3);
					has_pos = true;
				} else if (key == "rpy") {
					r.numbers(key, b.pose.rpy.data(), 3);
				} else if (key == "mass" && !b.is_static) {
					b.mass_kg = r.number(key);
					if (!(b.mass_kg > 0))
						r.fail("mass must be > 0");
					has_mass = true;
				} else if (key == "kinematic" && !b.is_static) {
					b.kinematic = true;
				} else if (key == "carries" && is_conv) {
					if (!r.more())
						r.fail("key 'carries' needs the name of a kinematic workpiece");
					const std::string pn = r.tok[r.at++];
					cv.piece = sc.box_index(pn);
					if (cv.piece < 0)
						r.fail("carries '" + pn + "': no such workpiece before this line");
					if (!sc.boxes[static_cast<size_t>(cv.piece)].kinematic)
						r.fail("carries '" + pn + "': not a kinematic workpiece");
					has_carries = true;
				} else if (key == "dir" && is_conv) {
					r.numbers(key, cv.dir.data(), 3);
					const double n = std::sqrt(cv.dir[0] * cv.dir[0] + cv.dir[1] * cv.dir[1] +
								   cv.dir[2] * cv.dir[2]);
					if (!(n > 1e-9))
						r.fail("dir must not be zero");
					for (double &v : cv.dir)
						v /= n;
					has_dir = true;
				} else if (key == "travel" && is_conv) {
					cv.travel_m = r.number(key);
					if (!(cv.travel_m > 0 && cv.travel_m <= 100))
						r.fail("travel must be > 0 and at most 100 m");
					has_travel = true;
				} else if (key == "speed" && is_conv) {
					cv.speed_m_s = r.number(key);
					if (!(cv.speed_m_s > 0 && cv.speed_m_s <= 3.2767))
						r.fail("speed must be > 0 and at most 3.2767 m/s (the encoder's 0.1 mm/s range)");
				} else if (key == "ramp" && is_conv) {
					cv.ramp_s = r.number(key);
					if (!(cv.ramp_s >= 0 && cv.ramp_s <= 60))
						r.fail("ramp must be 0..60 s");
				} else if (!r.contact_key(key, b.contact)) {
					r.fail("unknown key '" + key + "' (size, pos, rpy, " +
					       (is_conv ? "carries, dir, travel, speed, ramp, "
							: b.is_static ? "" : "mass, kinematic, ") +
					       "mu, stiffness, damping)");
				}
			}
			if (!has_size)
				r.fail("missing required key 'size'");
			if (!has_pos)
				r.fail("missing required key 'pos'");
			if (!b.is_static && !has_mass && !b.kinematic)
				r.fail("missing required key 'mass' (or 'kinematic')");
			if (b.kinematic && has_mass)
				r.fail("a kinematic workpiece has no mass");
			if (is_conv) {
				if (sc.conveyor.present)
					r.fail("a second conveyor (first on line " + std::to_string(sc.conveyor.line) +
					       "): at most one");
				if (!has_carries)
					r.fail("missing required key 'carries'");
				if (!has_dir)
					r.fail("missing required key 'dir'");
				if (!has_travel)
					r.fail("missing required key 'travel'");
				cv.present = true;
				cv.name = b.name;
				cv.line = lineno;
				cv.belt = static_cast<int>(sc.boxes.size());
				sc.conveyor = cv;
			}
			sc.boxes.push_back(b);
		} else {
			r.fail("unknown statement '" + kw + "' (gravity, robot, contact, table, workpiece, conveyor)");
		}
	}
	return sc;
}

Scene parse_scene_file(const std::string &path)
{
	std::ifstream f(path, std::ios::binary);
	if (!f)
		throw ParseError(path + ": cannot open");
	std::ostringstream s;
	s << f.rdbuf();
	return parse_scene_string(s.str(), path);
}

} // namespace primo::arm
