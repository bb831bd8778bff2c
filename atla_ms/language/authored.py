"""The project's own facts about each tool, from which the built-in corpus is composed.

For each tool and each of the paper's four features (shape, geometry, common use, purpose)
there are five facts, written as verb phrases about the tool. Every pair of facts (ten per
feature) becomes one paragraph of one or two sentences through a feature-specific sentence
frame (:mod:`atla_ms.language.compose`), so the ten paragraphs of a feature differ both in
wording and in which details they mention, as ten answers of a language model to the
paper's prompt would.
"""

FEATURES = ("shape", "geometry", "common use", "purpose")

#: tool -> (how the tool is named in a sentence, {feature: five facts})
FACTS: dict[str, tuple[str, dict[str, tuple[str, ...]]]] = {
    "axe": ("an axe", {
        "shape": ("has a long wooden handle that is roughly cylindrical", "carries a heavy steel head at one end", "has a handle that flares slightly at the end held by the hands", "ends in a wedge-shaped head with a sharpened edge", "has a blade edge that curves gently outward"),
        "geometry": ("is an elongated lever with most of its mass concentrated at the far end", "has a head that is perpendicular to the handle", "has a head that tapers from a thick back to a thin cutting edge", "is about forty centimetres long in its hatchet form", "has a handle whose cross-section is oval rather than round"),
        "common use": ("is used for chopping wood and splitting logs", "is swung with both hands or one hand to cut into timber", "is used to fell small trees and trim branches", "is carried on camping trips to prepare firewood", "is used to shape rough wooden beams"),
        "purpose": ("is meant to concentrate the energy of a swing onto a narrow edge", "splits wood fibres apart by driving its wedge into them", "exists to cut through material that a saw would take too long to cut", "turns the momentum of its heavy head into a deep cut", "gives the user leverage through its long handle"),
    }),
    "chisel": ("a chisel", {
        "shape": ("has a straight handle of wood or plastic", "has a flat steel blade attached to the handle", "ends in a bevelled cutting edge", "has a narrow rectangular blade", "has a metal ferrule where the blade meets the handle"),
        "geometry": ("is a long, slender tool with a wedge at its tip", "has a blade whose edge is ground at an angle of about twenty-five degrees", "has a handle that is thicker than the blade", "is straight along its whole length", "has a flat back and a sloped front face at the tip"),
        "common use": ("is used to carve and shape wood", "is struck with a mallet to cut joints in timber", "is used to pare away thin shavings from a surface", "is used by woodworkers to cut mortises and dovetails", "is pushed by hand to clean out corners"),
        "purpose": ("is designed to make clean, precise cuts with its sharp edge", "removes material in a controlled way where a saw cannot reach", "transfers a push or a blow into a narrow cutting edge", "lets a worker cut along a marked line exactly", "exists to shape recesses and grooves"),
    }),
    "crowbar": ("a crowbar", {
        "shape": ("is a long and thin steel bar", "has one end that is curved into a hook", "has a flattened, slightly bent tip at the other end", "has a curved end with a split claw", "looks like a straight rod with a hook at one end"),
        "geometry": ("is a long, slender bar of constant round cross-section", "bends through a half circle at its hooked end", "has a flat wedge at the tip of its straight end", "is mostly straight, with all of its curvature at one end", "is roughly forty centimetres long"),
        "common use": ("is used as a lever to pry things open", "is used to pull nails out of boards", "is jammed under heavy objects to lift them", "is used to pry apart crates and boards", "is used in demolition to separate nailed pieces"),
        "purpose": ("is used to leverage a small force into a large one", "exists to pry open objects that are stuck or nailed shut", "lets its curved end be jammed under an object to apply leverage", "multiplies force through its length as a lever", "serves to separate two pieces that are fastened together"),
    }),
    "shovel": ("a shovel", {
        "shape": ("has a long, cylindrical handle", "has a broad, scoop-shaped blade", "has a T-shaped grip at the top of the handle", "has a blade with raised sides and a pointed tip", "has a curved blade that can hold loose material"),
        "geometry": ("is a long shaft joined to a wide, shallow dish", "has a blade that is concave when seen from the front", "has a blade wider than the shaft by several times", "has a pointed tip at the end of its blade", "is about forty centimetres long in its camping form"),
        "common use": ("is used for digging holes in the ground", "is used to move soil, sand or snow", "is used to scoop up loose material and carry it", "is used in gardening to turn over soil", "is used to fill holes and trenches"),
        "purpose": ("is designed to lift and move loose material", "lets a person dig into the ground with the pointed blade", "holds material in its curved blade while it is carried", "turns a push on the handle into a cut into the soil", "exists to move bulk material quickly by hand"),
    }),
    "hacksaw": ("a hacksaw", {
        "shape": ("has a thin, toothed blade", "has a rigid C-shaped frame that holds the blade", "has a pistol-like grip at one end", "has a straight blade stretched between the two ends of the frame", "has fine teeth along the lower edge of the blade"),
        "geometry": ("is a rectangular frame with a blade along one long side", "has a blade about thirty centimetres long", "is flat and open in the middle", "has its handle set at an angle to the frame", "has a blade that is much thinner than the frame"),
        "common use": ("is used for cutting metal pipes and rods", "is used to cut plastic and wood as well as metal", "is pushed and pulled back and forth to saw", "is used by plumbers to cut pipes to length", "is used to cut bolts that are too long"),
        "purpose": ("is meant to cut hard materials with its fine teeth", "keeps the thin blade under tension so that it cuts straight", "makes narrow cuts in metal where other tools cannot", "removes material a little at a time with each stroke", "exists to cut through metal by hand"),
    }),
    "paintroller": ("a paint roller", {
        "shape": ("has a long, cylindrical roller covered in fabric", "has a handle at one end", "has a bent wire frame that connects the handle to the roller", "has a roller that spins freely on its axle", "looks like the number seven with a cylinder on its arm"),
        "geometry": ("has its roller axis perpendicular to the handle", "has a wide opening between the roller and the handle", "is made of a thick cylinder and a thin frame", "has a roller about eighteen centimetres wide", "is offset so that the handle does not touch the wall"),
        "common use": ("is used to apply paint evenly to walls and ceilings", "is dipped into a paint tray before it is rolled", "is used to paint large flat surfaces quickly", "is rolled up and down across a wall", "is used by decorators for interior painting"),
        "purpose": ("is designed to spread a thin, even coat of paint", "covers large areas faster than a brush", "holds paint in its fabric cover and releases it as it rolls", "exists to paint flat surfaces without brush marks", "lets the user reach far with one stroke"),
    }),
    "tweezer": ("a tweezer", {
        "shape": ("has two thin arms that meet at a point", "has two narrow metal strips joined at one end", "has pointed jaws at the tips of its arms", "is small enough to hold between two fingers", "has arms that spring apart when released"),
        "geometry": ("is a narrow V shape", "is only a few millimetres thick", "is about twelve centimetres long", "tapers from the joined end to fine tips", "is flat and symmetric about its long axis"),
        "common use": ("is used to pick up small objects", "is used to remove splinters and unwanted hair", "is used in electronics to place tiny components", "is pinched between the thumb and a finger", "is used in laboratories to handle samples"),
        "purpose": ("is meant to grip objects too small for fingers", "gives precise control over tiny things", "multiplies the precision of the fingers at its tips", "exists to hold small items without touching them directly", "lets the user grasp debris from the skin"),
    }),
    "whisk": ("a whisk", {
        "shape": ("has a long, thin handle", "has a series of wire loops at the end", "has loops made of metal wire", "has loops that form a rounded, balloon-like cage", "has loops gathered together where they meet the handle"),
        "geometry": ("has loops arranged around a central axis", "is a handle followed by an open, egg-shaped cage", "has loops that widen away from the handle and then close again", "is mostly empty space inside its cage", "is symmetric about the line of its handle"),
        "common use": ("is a kitchen utensil used to mix ingredients together", "is used to beat eggs and cream", "is used to incorporate air into a mixture", "is stirred rapidly in a bowl", "is used to blend sauces and batters smoothly"),
        "purpose": ("is designed to mix liquids quickly", "traps air with its wires as it moves", "breaks up lumps in a batter", "exists to whip cream and egg whites into foam", "lets many wires stir at the same time"),
    }),
    "needlenose": ("a pair of needle-nose pliers", {
        "shape": ("has a long, tapered nose", "has small jaws at the end of a slender nose", "has two handles that are squeezed together", "has a pivot joint between the handles and the jaws", "has a pointed tip"),
        "geometry": ("is long and narrow, with the jaws longer than in ordinary pliers", "tapers to a very thin point", "is symmetric about its long axis when closed", "is about eighteen centimetres long", "has jaws much narrower than the handles"),
        "common use": ("is used for gripping and bending wire", "is used to reach into tight spaces", "is used by electricians and jewellers", "is used to hold small objects", "is used to shape loops in wire"),
        "purpose": ("is meant to grip small objects precisely", "gives leverage through its handles and pivot", "reaches where fingers cannot fit", "exists to bend and position thin wire", "lets the user hold tiny parts firmly"),
    }),
    "plier": ("a plier", {
        "shape": ("has a pair of metal jaws with teeth", "has two handles that open and close the jaws", "has a pivot where the two halves cross", "has a short, strong head", "has a tapered head that becomes thinner toward the tip"),
        "geometry": ("is shaped like a long, narrow X when seen from above", "has a head shorter than its handles", "is about sixteen centimetres long", "is symmetric about its long axis", "has flat jaws with ridged gripping surfaces"),
        "common use": ("is a hand tool used for gripping objects", "is used to bend and cut wire", "is used to hold nuts while they are turned", "is used to pull out nails and staples", "is found in almost every household toolbox"),
        "purpose": ("is designed to multiply the grip of a hand", "uses lever action to squeeze its jaws shut", "holds objects that are too small or too hot to hold", "exists to grip, bend and cut", "gives a firm hold through its toothed jaws"),
    }),
    "gooseneck": ("a gooseneck plier", {
        "shape": ("has a long, narrow neck", "has a slightly curved head", "has two handles joined at a pivot", "has a bent nose that angles to one side", "has fine jaws at the end of its curved neck"),
        "geometry": ("bends at the neck by about twenty-five degrees", "is long and slender", "is asymmetric because its nose is angled", "is about nineteen centimetres long", "has jaws much thinner than its handles"),
        "common use": ("is commonly used to grip and bend small objects", "is used to reach around obstacles", "is used in electronics and jewellery work", "is used to hold wire in awkward places", "is used to retrieve small parts from tight spaces"),
        "purpose": ("is meant to reach into tight spaces with its neck", "gives extra leverage with its curved head", "lets the hand stay out of the line of sight", "exists to grip objects that straight pliers cannot reach", "holds small parts at an angle"),
    }),
    "plier-open": ("a pair of pliers held open", {
        "shape": ("is typically long and skinny with a grip at the end", "has two handles spread apart", "has its jaws opened wide", "has a pivot in the middle", "has toothed jaws at the front"),
        "geometry": ("is shaped like an open X", "has handles that diverge from the pivot", "has jaws that form a V", "is wider than it is when closed", "is about seventeen centimetres long"),
        "common use": ("is a hand tool used for gripping, bending and cutting", "is opened before it closes around an object", "is used to grab nuts and bolts", "is used to bend metal sheet", "is used to cut wire with its inner edges"),
        "purpose": ("is meant to close its jaws firmly around an object", "gives leverage through its long handles", "opens wide to accept large objects", "exists to hold and manipulate small parts", "lets a weak squeeze become a strong grip"),
    }),
    "mallet": ("a mallet", {
        "shape": ("has a large, cylindrical head", "has a long handle", "has a head made of rubber or wood", "has a head that is perpendicular to the handle", "has flat striking faces at both ends of its head"),
        "geometry": ("is T-shaped", "has a head much thicker than the handle", "has a barrel-shaped head about thirteen centimetres wide", "is about thirty centimetres long", "has its mass concentrated in the head"),
        "common use": ("is used to strike another object", "is a type of hammer", "is used to tap pieces of wood together", "is used to drive chisels", "is used to assemble furniture without marking it"),
        "purpose": ("is meant to deliver a blow without damaging the surface", "spreads the force of a strike over a wide face", "exists to drive objects with a soft but heavy head", "turns a swing into an impact", "lets the user strike firmly without denting wood"),
    }),
    "hammer": ("a hammer", {
        "shape": ("has a long, cylindrical handle", "has a heavy head", "has a flat striking face on one side of the head", "has a split, curved claw on the other side of the head", "has a steel head fixed to the end of the handle"),
        "geometry": ("is T-shaped, with the head across the end of the handle", "has most of its mass in the head", "has a head about twelve centimetres long", "is about thirty centimetres long", "has a claw that curves back toward the handle"),
        "common use": ("is used to drive nails into wood", "is used to pull nails out with its claw", "is swung so that the head strikes the target", "is used in carpentry and construction", "is used to break or shape objects"),
        "purpose": ("is meant to strike or hit another object", "concentrates the momentum of the swing in its heavy head", "exists to deliver a strong, precise impact", "gives leverage through its handle to pull nails", "turns the motion of the arm into force at the face"),
    }),
    "banana": ("a banana", {
        "shape": ("is generally long and curved", "has a thin skin and a fleshy inside", "tapers toward both ends", "has a short stem at one end", "has a thick yellow peel"),
        "geometry": ("is a curved cylinder that is thickest in the middle", "bends along a gentle arc", "has an inner curvature and an outer curvature", "is about twenty centimetres long", "is roughly round in cross-section"),
        "common use": ("is a fruit that is eaten raw", "is peeled before it is eaten", "is used in baking and desserts", "is blended into smoothies", "is packed as a snack"),
        "purpose": ("is a source of energy and potassium", "protects its soft flesh with its peel", "is meant to be eaten, not used as a tool", "can push small objects with its inner curve", "carries the seeds of the banana plant"),
    }),
    "fork": ("a fork", {
        "shape": ("is long and thin", "has several tines at the end", "has a flat handle", "has narrow prongs that are parallel", "widens from the handle into a head"),
        "geometry": ("is a flat strip that splits into four tines", "is only a few millimetres thick", "is about twenty centimetres long", "is symmetric about its long axis", "has tines about four centimetres long"),
        "common use": ("is a utensil used for eating", "is used to pierce food", "is used to lift food to the mouth", "is used to hold food while it is cut", "is laid beside the plate at meals"),
        "purpose": ("is meant to pick up solid food", "pierces food with its tines", "holds pieces of food steady", "exists so that food need not be touched by hand", "lets the user mix and toss salads"),
    }),
    "spoon": ("a spoon", {
        "shape": ("has a bowl-shaped container with a handle", "has a bowl that is oval", "has a handle that tapers toward the end", "has a shallow, concave bowl", "has a long, flat handle"),
        "geometry": ("is a shallow oval dish on the end of a flat strip", "has a bowl about six centimetres long", "is about nineteen centimetres long", "has a bowl wider than its handle", "is symmetric about its long axis"),
        "common use": ("is used to eat soup and cereal", "is used to stir drinks", "is used to transfer food from a container to the mouth", "is used to measure small amounts in cooking", "is used to serve food"),
        "purpose": ("is meant to transfer a liquid or semi-solid food", "holds liquid in its bowl", "exists to scoop and carry food", "lets the user stir without spilling", "carries a small measured amount"),
    }),
    "knife": ("a knife", {
        "shape": ("has a sharp, narrow blade", "has a pointed tip", "has a handle that is easy to grip", "has a blade with one sharpened edge", "has a bolster between the blade and the handle"),
        "geometry": ("is long and flat", "has a blade about twelve centimetres long", "tapers to a point at the end of the blade", "has a thin blade and a thicker handle", "is straight along its length"),
        "common use": ("is a common kitchen utensil used for cutting and slicing food", "is used to chop vegetables", "is used to cut meat", "is used to spread butter", "is used at the table to cut food"),
        "purpose": ("is meant to cut with its sharpened edge", "concentrates force on a thin edge", "exists to divide food into pieces", "pierces with its pointed tip", "lets the user slice thinly and cleanly"),
    }),
    "spatula": ("a spatula", {
        "shape": ("has a flat, usually slightly convex, blade", "has a long handle", "has a thin blade attached to a handle", "has a wide, rectangular blade", "has an angled neck between the handle and the blade"),
        "geometry": ("is a flat plate on the end of a rod", "has a blade wider than the handle", "has its blade offset below the handle", "is about thirty centimetres long", "has a blade only a few millimetres thick"),
        "common use": ("is a kitchen utensil used to turn food that is being cooked", "is used to flip pancakes and burgers", "is used to lift food from a pan", "is used to spread and mix food", "is slid under food on a hot surface"),
        "purpose": ("is meant to lift and flip food", "slides under food with its thin blade", "keeps the hand away from the heat", "exists to spread, mix and turn", "supports food on its wide blade"),
    }),
    "scissors": ("a pair of scissors", {
        "shape": ("has two metal blades connected at a pivot point", "has two finger loops at the handles", "has blades that taper to points", "has straight blades that cross each other", "has handles shaped like rings"),
        "geometry": ("is long and narrow when closed", "has blades that overlap along their length", "has two round loops behind the pivot", "is about nineteen centimetres long", "is nearly symmetric about its long axis"),
        "common use": ("is a cutting tool used for paper and fabric", "is used to cut string and tape", "is used in offices and schools", "is used by tailors to cut cloth", "is used to trim hair"),
        "purpose": ("is meant to cut by shearing between two blades", "uses the lever action of its pivot", "exists to make clean, controlled cuts", "lets the fingers open and close the blades", "cuts thin materials along a line"),
    }),
    "wrench": ("a wrench", {
        "shape": ("is typically long and slender", "has an open jaw at one end", "has a closed ring at the other end", "has a flat handle", "has jaws shaped to fit a nut"),
        "geometry": ("is a flat bar with a shaped head at each end", "is only a few millimetres thick", "is about twenty centimetres long", "has a U-shaped opening on one end", "has its heads slightly wider than its bar"),
        "common use": ("is used to tighten and loosen nuts and bolts", "is used by mechanics", "is used in plumbing", "is turned around the bolt to apply torque", "is used to assemble machines"),
        "purpose": ("is meant to apply torque to an object", "gives leverage through its length", "grips the flat sides of a nut", "exists to turn fasteners that fingers cannot", "multiplies the turning force of the hand"),
    }),
    "screwdriver": ("a screwdriver", {
        "shape": ("has a cylindrical handle", "has a thin metal shaft", "has a flattened tip that fits into a screw", "has a handle with flat sides so that it does not roll", "has a pointed end"),
        "geometry": ("can be described as a cylindrical shape with a pointed end", "has a shaft much thinner than its handle", "is straight along its length", "is about twenty-two centimetres long", "is symmetric about its long axis"),
        "common use": ("is a tool used to insert and remove screws", "is turned by hand to drive screws", "is used to assemble furniture", "is used to open battery covers", "is used by electricians"),
        "purpose": ("is meant to turn screws", "transfers the twist of the hand to the screw", "exists to fasten and unfasten", "fits its tip into the slot of a screw", "gives torque through the width of its handle"),
    }),
    "clamp": ("a clamp", {
        "shape": ("has a C-shaped frame", "has a threaded screw through one arm", "has a swivel pad at the end of the screw", "has a small T-shaped handle for turning the screw", "has two jaws facing each other"),
        "geometry": ("is typically a rectangular or U-shaped object", "is about thirteen centimetres across", "has an opening between its jaws", "is flat and rigid", "has a screw that runs across the opening"),
        "common use": ("is a mechanical device used to temporarily hold objects together", "is used to hold wood while glue dries", "is used to fix a workpiece to a table", "is tightened by turning its screw", "is used in woodworking and metalworking"),
        "purpose": ("is meant to press two things together", "holds objects firmly without hands", "exists to keep parts in place", "applies pressure through its screw", "frees both hands for the work"),
    }),
    "wok": ("a wok", {
        "shape": ("is a deep, round bowl with sloping sides", "has a long handle", "has a rounded bottom", "is a concave cooking pan", "has a thin metal wall"),
        "geometry": ("is a wide, shallow shell", "is about twenty-two centimetres across", "has a handle that sticks out from its rim", "is symmetric about its vertical axis", "is concave on the inside"),
        "common use": ("is a concave-shaped cooking utensil most commonly used in Chinese cuisine", "is used for stir-frying", "is used to deep-fry and steam", "is placed over a strong flame", "is tossed to move food around"),
        "purpose": ("is meant to cook food quickly at high heat", "concentrates heat at its bottom", "keeps food inside with its sloping sides", "exists for fast, even frying", "lets food be tossed without spilling"),
    }),
    "pickaxe": ("a pickaxe", {
        "shape": ("has a handle attached to a head", "has a curved head with a pointed end", "has a long wooden handle", "has a head that is perpendicular to the handle", "has a head that tapers to points at both ends"),
        "geometry": ("is T-shaped", "has a head that curves back toward the handle", "is about thirty-five centimetres long in its hand form", "has most of its mass in the head", "has a head about twenty centimetres wide"),
        "common use": ("is used to break up rocks and other materials", "is swung to dig into hard ground", "is used in mining and construction", "is used to loosen compacted soil", "is used to break ice"),
        "purpose": ("is meant to concentrate force on its point", "breaks hard material with a heavy blow", "exists to dig where a shovel cannot", "uses its handle as a lever to pry loose rock", "turns a swing into penetration"),
    }),
    "faucet": ("a faucet", {
        "shape": ("is typically a small, thin, spout-like fixture", "has a curved spout", "has a lever handle", "has a round body", "has a flat, square mounting flange"),
        "geometry": ("has a spout that curves through a half circle", "is about fifteen centimetres long", "has a relatively flat head at the end of the spout", "is mostly hollow tubes", "is asymmetric, with the spout on one side"),
        "common use": ("is a valve used to release water from a plumbing fixture", "is mounted on sinks and bathtubs", "is turned on and off with its lever", "is used to fill glasses and pots", "is found in kitchens and bathrooms"),
        "purpose": ("is meant to control the flow of water", "directs water downward through its spout", "exists to mix hot and cold water", "lets water be released on demand", "keeps water inside the pipe until it is opened"),
    }),
    "dustpan": ("a dustpan", {
        "shape": ("has a small, shallow pan with a handle", "has a flat bottom", "has flared sides", "has a raised back wall", "has a short handle attached to one side"),
        "geometry": ("is a concave scoop with a flat bottom", "is about twenty centimetres wide", "is open on its front edge", "has walls only a few centimetres high", "is thin and lightweight"),
        "common use": ("is a tool used for sweeping up dust and small debris", "is held on the floor while dirt is swept into it", "is used together with a brush or broom", "is used to carry debris to the bin", "is used to clean floors"),
        "purpose": ("is meant to collect dirt from a surface", "holds debris with its raised walls", "exists to move sweepings without touching them", "lets dirt slide in over its thin front edge", "keeps small debris together"),
    }),
    "trowel": ("a trowel", {
        "shape": ("is generally a small hand tool with a pointed, scoop-shaped blade", "has a handle to be grasped", "has a flat, triangular blade", "has a blade that is slightly curved", "has a neck that lifts the handle above the blade"),
        "geometry": ("has a blade that tapers to a point", "has its handle offset above the blade", "is about twenty-eight centimetres long", "has a blade about eight centimetres wide", "is symmetric about its long axis"),
        "common use": ("is a small, hand-held gardening tool used for digging", "is used for planting bulbs and seedlings", "is used for transferring small amounts of soil", "is used for scooping", "is used to spread mortar and plaster"),
        "purpose": ("is meant to dig small holes", "scoops material with its curved blade", "exists to move soil precisely", "lets the user grip the handle firmly while pushing", "cuts into soil with its pointed tip"),
    }),
    "ladle": ("a ladle", {
        "shape": ("has a long, curved handle", "has a large, deep, spoon-like bowl", "has a hook or loop at the end of the handle", "has a round bowl", "has a handle that rises from the bowl"),
        "geometry": ("is a deep hemisphere on the end of a long rod", "has a bowl about eight centimetres across", "is about thirty-three centimetres long", "has its handle at an angle to the bowl", "is symmetric about its long axis"),
        "common use": ("is a tool used to transfer liquids from one container to another", "is used to serve soup", "is dipped into a pot", "is used to pour sauces", "is hung on a hook by its loop"),
        "purpose": ("is meant to carry liquid without spilling", "holds a measured amount in its deep bowl", "keeps the hand away from hot liquid", "exists to serve from deep pots", "lets liquid be poured from its rim"),
    }),
    "tongs": ("a pair of tongs", {
        "shape": ("has a thin, curved metal shaft", "has two flat metal paddles at the end", "has two long arms joined at one end", "has a spring loop at its hinge", "has arms that open apart when released"),
        "geometry": ("is a long, narrow V", "is about twenty-six centimetres long", "is symmetric about its long axis", "has paddles wider than its arms", "is thin and light"),
        "common use": ("is a device used to grip and hold objects", "is used to turn food on a grill", "is used to serve salad", "is squeezed to close its paddles", "is used to pick up hot items"),
        "purpose": ("is meant to grasp objects at a distance", "keeps the hand away from heat", "holds food between its paddles", "exists to pick up things that should not be touched", "lets a squeeze close the two arms"),
    }),
    "gavel": ("a gavel", {
        "shape": ("is a small hammer", "has a barrel-shaped wooden head", "has a short handle", "has decorative bands around its head", "has a rounded knob at the end of the handle"),
        "geometry": ("is T-shaped", "has a head about nine centimetres wide", "is about twenty-five centimetres long", "has a head thicker than its handle", "is symmetric about the axis of its handle"),
        "common use": ("is used by a presiding officer to maintain order", "is struck on a sound block", "is used by auctioneers to signal a sale", "is used in courtrooms", "is used at meetings"),
        "purpose": ("is meant to strike a block of wood to make a sound", "signals the start and end of a session", "exists to call for attention", "delivers light, loud blows", "is a symbol of authority"),
    }),
    "squeegee": ("a squeegee", {
        "shape": ("is a rod-shaped tool with a flat, blunt edge", "has a small handle", "has a rubber blade", "has a blade holder across the end of the handle", "is shaped like the letter T"),
        "geometry": ("has a blade about twenty-five centimetres wide", "has its blade perpendicular to its handle", "is flat at its working edge", "is about seventeen centimetres long", "is symmetric about its handle"),
        "common use": ("is used to remove water from a surface", "is used to clean windows", "is pulled across glass in overlapping strokes", "is used in showers", "is used to spread liquids evenly"),
        "purpose": ("is meant to wipe liquid off a smooth surface", "pushes water ahead of its rubber edge", "exists to leave surfaces dry without streaks", "seals against the surface with its flexible blade", "clears a wide strip with every stroke"),
    }),
    "powerdrill": ("a power drill", {
        "shape": ("is typically cylindrical in shape, with a handle attached to one side", "has a chuck on the front for holding drill bits", "has a pistol grip", "has a battery pack at the bottom of the grip", "has a trigger under the body"),
        "geometry": ("is shaped like a pistol", "is about twenty-six centimetres long", "has a body thicker than its bit", "has its grip at a right angle to its body", "is heavy for its size"),
        "common use": ("is a tool used to create holes in various materials", "is used to fasten screws or bolts", "is used in construction and home repair", "is held by its grip while the trigger is pulled", "is used with many kinds of bits"),
        "purpose": ("is meant to spin a bit at high speed", "drives screws faster than by hand", "exists to drill clean holes", "turns electrical power into rotation", "lets one hand control the speed with the trigger"),
    }),
    "wineglass": ("a wineglass", {
        "shape": ("is a glass with a small bowl and a long stem", "has a round foot", "has a long, thin stem", "has a bowl that is larger at the bottom than the top", "has a thin, delicate wall"),
        "geometry": ("is tall and symmetric about its vertical axis", "is about seventeen centimetres tall", "has a bowl about eight centimetres wide", "has a stem much thinner than its bowl and foot", "narrows at the rim of its bowl"),
        "common use": ("is used to serve wine", "is often used in restaurants", "is held by its stem", "is filled about one third full", "is used to taste and smell wine"),
        "purpose": ("is meant to hold wine while keeping the hand from warming it", "concentrates the aroma with its narrowing rim", "exists to present wine", "lets the wine be swirled in its bowl", "keeps fingerprints off the bowl through its stem"),
    }),
    "shoehorn": ("a shoehorn", {
        "shape": ("is a curved, rod-shaped object", "has a curved or stepped blade", "has a hole at the end of its handle", "has a trough-like body", "widens toward its tip"),
        "geometry": ("is a strip of a curved shell", "is about twenty centimetres long", "is concave on one side", "is only a few millimetres thick", "is symmetric about its long axis"),
        "common use": ("is used to assist in putting on shoes", "is placed at the heel inside the shoe", "is hung on a hook by its hole", "is used with tight shoes", "is kept near the front door"),
        "purpose": ("is designed to help slide a shoe onto the foot", "guides the heel over the back of the shoe", "keeps the back of the shoe from folding", "exists to ease the foot in without bending", "lets the heel slide in smoothly"),
    }),
    "horseshoe": ("a horseshoe", {
        "shape": ("is a U-shaped metal bar", "is typically U-shaped, with two large curves", "has two thickened ends", "is flat", "has holes for nails along its curve"),
        "geometry": ("is a flat arc of more than half a circle", "is about thirteen centimetres across", "is open on one side", "is symmetric about its middle", "is thin compared to its width"),
        "common use": ("is nailed to the hooves of a horse", "is used in the game of horseshoes", "is hung above doors for luck", "is made by a farrier", "is replaced every few weeks"),
        "purpose": ("is meant to protect a horse's hoof from wear", "gives the hoof grip on hard ground", "exists to spread the load on the hoof", "is a symbol of good luck", "keeps the hoof from cracking"),
    }),
}
