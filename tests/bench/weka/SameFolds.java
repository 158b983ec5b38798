// Weka on the workbench's own folds (bench_weka.py): one JVM, every fold of one scheme.
//
// Usage: java -cp weka.jar:. SameFolds TABLE.arff FOLDS.txt SCHEME [OPTIONS...]
// FOLDS.txt: one fold per line, "train row positions<TAB>test row positions" (0-based, space
// separated, positions in TABLE's row order). The class is the last attribute, as in the
// Experimenter. Prints one line per fold: "<fold index> <correct> <test rows>".
//
// Written by hand: Weka's Experimenter draws its own folds (java.util.Random per run), and no
// Weka command line evaluates on given row sets; this is the smallest driver that does.

import java.io.BufferedReader;
import java.io.FileReader;

import weka.classifiers.Classifier;
import weka.core.Instance;
import weka.core.Instances;
import weka.core.Utils;
import weka.core.converters.ConverterUtils.DataSource;

public class SameFolds {
    private static Instances subset(Instances data, String positions) {
        String[] parts = positions.trim().split(" ");
        Instances out = new Instances(data, parts.length);
        for (String p : parts) {
            out.add(data.instance(Integer.parseInt(p)));
        }
        return out;
    }

    public static void main(String[] args) throws Exception {
        Instances data = DataSource.read(args[0]);
        data.setClassIndex(data.numAttributes() - 1);
        String scheme = args[2];
        String[] options = new String[args.length - 3];
        System.arraycopy(args, 3, options, 0, options.length);
        BufferedReader folds = new BufferedReader(new FileReader(args[1]));
        String line;
        int index = 0;
        while ((line = folds.readLine()) != null) {
            String[] halves = line.split("\t");
            Instances train = subset(data, halves[0]);
            Instances test = subset(data, halves[1]);
            Classifier model = Classifier.forName(scheme, options.clone());
            model.buildClassifier(train);
            int correct = 0;
            for (int i = 0; i < test.numInstances(); i++) {
                Instance row = test.instance(i);
                if (model.classifyInstance(row) == row.classValue()) {
                    correct++;
                }
            }
            System.out.println(index + " " + correct + " " + test.numInstances());
            index++;
        }
        folds.close();
    }
}
